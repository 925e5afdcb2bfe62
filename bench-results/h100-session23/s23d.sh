#!/bin/bash
# Session 23, call D (same binaries as call C, the machine still warm): the defaults against
# --gather-rounds 1 (no balanced refinement, no hold) at cornell-teapot 512x384, interleaved, and
# host timelines of the cache phase at 2 and 16 spp.
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null 2>&1; done; ldconfig
cd .gpu
cat COMMIT
T=scenes/cornell-teapot/cornell-teapot.obj; RT=references/cornell-teapot/512x384/reference.exr
W5="--width 512 --height 384"
timeout 30 ./candela bench --backend wgpu $W5 $T --reference $RT --mode pt --spp 64,64,64,64,64,64 -o $OUT/w > /dev/null 2>&1
nvidia-smi --query-gpu=name,clocks.sm --format=csv,noheader
run() { n=$1; shift 1; timeout 120 ./candela bench --backend wgpu --time-limit 30 "$@" -o $OUT/$n > $OUT/$n.log 2>&1; echo "== $n $*" | sed -E 's/scenes\/[^ ]*|references\/[^ ]*//g'; grep -E "^spp|time to|error" $OUT/$n.log | sed -E 's/\(estimated [^)]*\)//' | tail -6; }
for i in 1 2; do
  run hy512-$i $W5 $T --reference $RT --spp 2,4,8,16
  run g1-512-$i $W5 $T --reference $RT --spp 2,4,8,16 --gather-rounds 1
done
pc() { n=$1; shift 1; timeout 60 ./profile_cache --scenes scenes --scene cornell-teapot --runs 3 "$@" > $OUT/pc-$n.txt 2>&1; echo "== $n $*"; grep -E "cache phase [0-9]|steps:|render |GPU time|from [0-9]" $OUT/pc-$n.txt | sed -E 's/ in [0-9]+ dispatches:/:/' | cut -c1-200; }
timeout 30 ./candela bench --backend wgpu $W5 $T --reference $RT --mode pt --spp 64,64,64,64,64,64 -o $OUT/w > /dev/null 2>&1
pc 512-2 $W5 --spp 2 --host-trace $OUT/ht-512-2.txt
pc 512-16 $W5 --spp 16 --host-trace $OUT/ht-512-16.txt
nvidia-smi --query-gpu=clocks.sm --format=csv,noheader
rm -f $OUT/w* $OUT/*.exr $OUT/*.png
cd $OUT && tar czf /tmp/all.tgz *.log *.csv *.txt && mv /tmp/all.tgz $OUT/all.tgz && rm -f *.log *.csv *.txt
