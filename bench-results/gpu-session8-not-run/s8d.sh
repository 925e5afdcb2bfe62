#!/bin/bash
# Session 8, call D (the last device seconds): cornell-teapot at 1024x768, hybrid against pt, at 42ce4f0.
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null 2>&1; done; ldconfig
cd .gpu
nvidia-smi --query-gpu=name --format=csv,noheader
T=scenes/cornell-teapot/cornell-teapot.obj; RT2=references/cornell-teapot/1024x768/reference.exr
run() { n=$1; shift; timeout 25 ./candela bench --backend wgpu --width 1024 --height 768 --time-limit 10 "$@" -o $OUT/$n > $OUT/$n.log 2>&1; echo "== $n"; grep -E "^spp" $OUT/$n.log | tail -6; }
run hy-teapot-1024 $T --reference $RT2 --mode hybrid --spp 1,2,4,8
run pt-teapot-1024 $T --reference $RT2 --mode pt --spp 32,48,64,128
run hy-teapot-1024-cheap $T --reference $RT2 --mode hybrid --spp 1,2,4,8 --gather-rounds 1 --coverage-passes 0
rm -f $OUT/*.png $OUT/*.exr $OUT/*.csv
