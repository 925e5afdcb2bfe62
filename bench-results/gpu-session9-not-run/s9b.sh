#!/bin/bash
# Session 9, call B (call A trimmed to what failed starts left of the budget), at fd26f41: the host
# timeline of a cheap-cache hybrid render and of pt (cornell-teapot 512x384), then time to error,
# hybrid against pt, at 512x384 and 1024x768.
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null 2>&1; done; ldconfig
cd .gpu
nvidia-smi --query-gpu=name --format=csv,noheader
T=scenes/cornell-teapot/cornell-teapot.obj
RT=references/cornell-teapot/512x384/reference.exr; RT2=references/cornell-teapot/1024x768/reference.exr
B="./candela bench --backend wgpu --width 512 --height 384 --time-limit 10"
B2="./candela bench --backend wgpu --width 1024 --height 768 --time-limit 10"
run() { n=$1; shift; timeout 20 $B "$@" -o $OUT/$n > $OUT/$n.log 2>&1; echo "== $n"; grep -E "^spp|cache" $OUT/$n.log | tail -7; }
run2() { n=$1; shift; timeout 20 $B2 "$@" -o $OUT/$n > $OUT/$n.log 2>&1; echo "== $n"; grep -E "^spp|cache" $OUT/$n.log | tail -7; }
P="./profile_cache --scenes scenes --scene cornell-teapot --runs 3"
echo "== host trace cheap"; timeout 40 $P --spp 4 --gather-rounds 1 --coverage-passes 0 --host-trace $OUT/ht-cheap.csv > $OUT/ht-cheap.txt 2>&1; grep -vE "^    (Gather|Trace|GBuffer|Upload)" $OUT/ht-cheap.txt | tail -42
run hy-teapot-cheap $T --reference $RT --mode hybrid --spp 2,4,6,8,16 --gather-rounds 1 --coverage-passes 0
run pt-teapot $T --reference $RT --mode pt --spp 32,48,64,128
run2 hy-teapot-1024 $T --reference $RT2 --mode hybrid --spp 1,2,4,8
run2 pt-teapot-1024 $T --reference $RT2 --mode pt --spp 32,48,64,128
echo "== host trace pt"; timeout 40 $P --pt --spp 64 --host-trace $OUT/ht-pt.csv > $OUT/ht-pt.txt 2>&1; grep -A14 "host timeline" $OUT/ht-pt.txt
for v in "--bounce-chunk 1 --tail-lanes 262144" "--tail-lanes 0"; do
  n=$(echo "$v" | tr -d ' -'); echo "== pc cheap $v"; timeout 40 $P --spp 4 --gather-rounds 1 --coverage-passes 0 $v --host-trace $OUT/ht-$n.csv > $OUT/pc-$n.txt 2>&1; grep -E "cache phase [0-9]|render |from" $OUT/pc-$n.txt
done
run2 hy-teapot-1024-cheap $T --reference $RT2 --mode hybrid --spp 1,2,4,8 --gather-rounds 1 --coverage-passes 0
rm -f $OUT/*.png $OUT/*.exr
