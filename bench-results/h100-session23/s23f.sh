#!/bin/bash
# Session 23, call F: the edge map's summed-area tables in parallel bands (eee5300) against ac04be4:
# bench_cache_host on the device's 16 cores, profile_cache of the defaults (old/new interleaved), then
# cornell-teapot 512x384 ladders of both with pt beside them.
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null 2>&1; done; ldconfig
cd .gpu
cat COMMIT; nproc
T=scenes/cornell-teapot/cornell-teapot.obj; RT=references/cornell-teapot/512x384/reference.exr
W5="--width 512 --height 384"
for b in bench_cache_host-old bench_cache_host; do echo "== $b"; timeout 120 ./$b $T $W5 | grep -E "edge map|placement|sum"; done
timeout 30 ./candela bench --backend wgpu $W5 $T --reference $RT --mode pt --spp 64,64,64,64,64,64 -o $OUT/w > /dev/null 2>&1
nvidia-smi --query-gpu=name,clocks.sm --format=csv,noheader
pc() { b=$1; n=$2; shift 2; timeout 60 ./$b --scenes scenes --scene cornell-teapot --runs 5 "$@" > $OUT/pc-$n.txt 2>&1; echo "== $b $n"; grep -E "cache phase [0-9]|steps:|render " $OUT/pc-$n.txt; }
for r in 1 2; do pc profile_cache-old old-$r $W5 --spp 16; pc profile_cache new-$r $W5 --spp 16; done
run() { b=$1; n=$2; shift 2; timeout 120 ./$b bench --backend wgpu --time-limit 30 "$@" -o $OUT/$n > $OUT/$n.log 2>&1; echo "== $b $n"; grep -E "^spp|time to" $OUT/$n.log | sed -E 's/\(estimated [^)]*\)//' | tail -6; }
run candela pt512 $W5 $T --reference $RT --mode pt --spp 32,48,64,128
for i in 1 2; do run candela-old old512-$i $W5 $T --reference $RT --spp 2,4,8,16; run candela new512-$i $W5 $T --reference $RT --spp 2,4,8,16; done
nvidia-smi --query-gpu=clocks.sm --format=csv,noheader
rm -f $OUT/w* $OUT/*.exr $OUT/*.png
cd $OUT && tar czf /tmp/all.tgz *.log *.csv *.txt && mv /tmp/all.tgz $OUT/all.tgz && rm -f *.log *.csv *.txt
