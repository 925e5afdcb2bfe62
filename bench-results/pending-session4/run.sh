#!/bin/bash
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null 2>&1; done; ldconfig
cd .gpu
nvidia-smi --query-gpu=name,driver_version --format=csv,noheader
S="--scenes scenes --references references --repeats 40"
echo "== bench_wgpu rays"; timeout 150 ./bench_wgpu $S --rays-only --out $OUT/full > $OUT/full.txt 2> $OUT/full.log; cat $OUT/full.txt; [ -s $OUT/full.txt ] || grep -E "Mrays/s|samples/s" $OUT/full.log | tail -80
T=scenes/cornell-teapot/cornell-teapot.obj; C=scenes/conference/conference.obj
RT=references/cornell-teapot/512x384/reference.exr; RC=references/conference/512x384/reference.exr
B="./candela bench --backend wgpu --width 512 --height 384 --time-limit 30"
run() { n=$1; shift; timeout 60 $B "$@" -o $OUT/$n > $OUT/$n.log 2>&1; echo "== $n"; grep -E "^cache|^spp" $OUT/$n.log | tail -9; }
run hy-conf $C --reference $RC --mode hybrid --spp 1,4,16,64,256,1024
run pt-conf $C --reference $RC --mode pt --spp 256,1024,2048
run hy-teapot $T --reference $RT --mode hybrid --spp 1,4,16,64,256
run pt-teapot $T --reference $RT --mode pt --spp 4,16,64,256
rm -f $OUT/*.png $OUT/*.exr
echo "== profile_cache"; timeout 60 ./profile_cache --scenes scenes > $OUT/pc.txt 2> $OUT/pc.log; cat $OUT/pc.txt
echo "== profile_cache_prev"; timeout 40 ./profile_cache_prev --scenes scenes --scene conference > $OUT/pcp.txt 2> $OUT/pcp.log; cat $OUT/pcp.txt
echo "== paired (conference rays)"; timeout 60 ./bench_wgpu_paired $S --rays-only --scene conference --out $OUT/paired > $OUT/paired.txt 2> $OUT/paired.log; grep -E "^(conference)" $OUT/paired.txt
