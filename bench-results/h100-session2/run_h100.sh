#!/bin/bash
# One device session: every GPU benchmark, short table last.
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null 2>&1; done; ldconfig
cd .gpu
nvidia-smi --query-gpu=name,driver_version --format=csv,noheader > $OUT/gpu.txt 2>&1
lscpu | grep "Model name" >> $OUT/gpu.txt
(timeout 150 ./bench_wgpu --scenes scenes --references references --out $OUT/bench --time-budget 8 --repeats 5 --throughput-spp 64 > $OUT/bench_table.txt 2> $OUT/bench_log.txt) || echo "bench_wgpu rc=$?" >> $OUT/bench_table.txt
T=scenes/cornell-teapot/cornell-teapot.obj; C=scenes/conference/conference.obj
RT=references/cornell-teapot/512x384/reference.exr; RC=references/conference/512x384/reference.exr
B="./candela bench --backend wgpu --width 512 --height 384 --time-limit 30"
timeout 20 $B $T --reference $RT --mode pt --spp 4,16,64,256,1024 -o $OUT/gpu-pt-teapot > $OUT/gpu-pt-teapot.log 2>&1
timeout 20 $B $T --reference $RT --mode hybrid --spp 1,4,16,64,256 -o $OUT/gpu-hybrid-teapot > $OUT/gpu-hybrid-teapot.log 2>&1
timeout 60 $B $C --reference $RC --mode pt --spp 16,64,256,1024 -o $OUT/gpu-pt-conference > $OUT/gpu-pt-conference.log 2>&1
timeout 45 $B $C --reference $RC --mode hybrid --spp 1,4,16,64,256 -o $OUT/gpu-hybrid-conference > $OUT/gpu-hybrid-conference.log 2>&1
rm -f $OUT/*.exr
cat $OUT/gpu.txt; cat $OUT/bench_table.txt
for l in $OUT/gpu-*.log; do echo "== $l"; tail -6 $l; done
