#!/bin/bash
# Session 11, short call (about two minutes): the questions of s10a.sh that decide issue 5's
# open pair, most important first. The megakernel (--tail-lanes 4294967295) against the default,
# in the cheap cache phase's host timeline and in time to error for cornell-teapot at 512x384
# (hybrid cheap and pt), then 1024x768 (hybrid cheap, pt).
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null 2>&1; done; ldconfig
cd .gpu
nvidia-smi --query-gpu=name --format=csv,noheader
T=scenes/cornell-teapot/cornell-teapot.obj
RT=references/cornell-teapot/512x384/reference.exr; RT2=references/cornell-teapot/1024x768/reference.exr
B="./candela bench --backend wgpu --width 512 --height 384 --time-limit 10"
B2="./candela bench --backend wgpu --width 1024 --height 768 --time-limit 10"
run() { n=$1; shift; timeout 20 $B "$@" -o $OUT/$n > $OUT/$n.log 2>&1; echo "== $n"; grep -E "^spp|time to" $OUT/$n.log | tail -7; }
run2() { n=$1; shift; timeout 20 $B2 "$@" -o $OUT/$n > $OUT/$n.log 2>&1; echo "== $n"; grep -E "^spp|time to" $OUT/$n.log | tail -7; }
MK="--tail-lanes 4294967295"; CHEAP="--gather-rounds 1 --coverage-passes 0"
P="./profile_cache --scenes scenes --scene cornell-teapot --runs 3"
echo "== pc cheap"; timeout 40 $P --spp 4 $CHEAP --host-trace $OUT/ht-cheap.csv > $OUT/ht-cheap.txt 2>&1; grep -E "cache phase [0-9]|steps|render |from" $OUT/ht-cheap.txt
echo "== pc cheap megakernel"; timeout 40 $P --spp 4 $CHEAP $MK --host-trace $OUT/ht-cheap-mk.csv > $OUT/ht-cheap-mk.txt 2>&1; grep -E "cache phase [0-9]|steps|render |from" $OUT/ht-cheap-mk.txt
run pt-teapot $T --reference $RT --mode pt --spp 32,48,64,128
run pt-teapot-mk $T --reference $RT --mode pt --spp 32,48,64,128 $MK
run hy-teapot-cheap $T --reference $RT --mode hybrid --spp 2,4,6,8,16 $CHEAP
run hy-teapot-cheap-mk $T --reference $RT --mode hybrid --spp 2,4,6,8,16 $CHEAP $MK
run hy-teapot-mk $T --reference $RT --mode hybrid --spp 2,4,8,16 $MK
run2 pt-teapot-1024 $T --reference $RT2 --mode pt --spp 32,48,64,128
run2 hy-teapot-1024-cheap $T --reference $RT2 --mode hybrid --spp 1,2,4,8 $CHEAP
run2 hy-teapot-1024-cheap-mk $T --reference $RT2 --mode hybrid --spp 1,2,4,8 $CHEAP $MK
rm -f $OUT/*.png $OUT/*.exr
