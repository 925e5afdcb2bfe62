#!/bin/bash
# Session 7, call B (a trimmed call A: the device budget was nearly spent on failed starts):
# cornell-teapot time to error at 1024x768 and 512x384, hybrid against pt, at 9882dae.
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null 2>&1; done; ldconfig
cd .gpu
nvidia-smi --query-gpu=name --format=csv,noheader
T=scenes/cornell-teapot/cornell-teapot.obj
RT=references/cornell-teapot/512x384/reference.exr; RT2=references/cornell-teapot/1024x768/reference.exr
B="./candela bench --backend wgpu --width 512 --height 384 --time-limit 20"
B2="./candela bench --backend wgpu --width 1024 --height 768 --time-limit 20"
run() { n=$1; shift; timeout 30 $B "$@" -o $OUT/$n > $OUT/$n.log 2>&1; echo "== $n"; grep -E "^spp" $OUT/$n.log | tail -8; }
run2() { n=$1; shift; timeout 30 $B2 "$@" -o $OUT/$n > $OUT/$n.log 2>&1; echo "== $n"; grep -E "^spp" $OUT/$n.log | tail -8; }
run2 hy-teapot-1024-cheap $T --reference $RT2 --mode hybrid --spp 1,2,4,8 --gather-rounds 1 --coverage-passes 0
run2 pt-teapot-1024 $T --reference $RT2 --mode pt --spp 32,48,64,128
run hy-teapot-cheap $T --reference $RT --mode hybrid --spp 2,4,6,8,16 --gather-rounds 1 --coverage-passes 0
run pt-teapot $T --reference $RT --mode pt --spp 32,48,64,128
run2 hy-teapot-1024 $T --reference $RT2 --mode hybrid --spp 1,2,4,8
run hy-teapot $T --reference $RT --mode hybrid --spp 2,4,8,16
run hy-teapot-cov1 $T --reference $RT --mode hybrid --spp 2,4,8,16 --gather-rounds 1 --coverage-passes 1
rm -f $OUT/*.png $OUT/*.exr $OUT/*.csv
