#!/bin/bash
# Session 8, call C (the smallest set, for what failed starts left of the device budget), at
# 42ce4f0: cornell-teapot time to error at 1024x768 and 512x384, cheap-cache hybrid against pt.
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null 2>&1; done; ldconfig
cd .gpu
nvidia-smi --query-gpu=name --format=csv,noheader
T=scenes/cornell-teapot/cornell-teapot.obj
RT=references/cornell-teapot/512x384/reference.exr; RT2=references/cornell-teapot/1024x768/reference.exr
run() { n=$1; w=$2; h=$3; shift 3; timeout 25 ./candela bench --backend wgpu --width $w --height $h --time-limit 15 "$@" -o $OUT/$n > $OUT/$n.log 2>&1; echo "== $n"; grep -E "^spp" $OUT/$n.log | tail -6; }
run hy-teapot-1024 1024 768 $T --reference $RT2 --mode hybrid --spp 1,2,4,8
run pt-teapot-1024 1024 768 $T --reference $RT2 --mode pt --spp 32,48,64,128
run hy-teapot-cheap 512 384 $T --reference $RT --mode hybrid --spp 2,4,6,8,16 --gather-rounds 1 --coverage-passes 0
run pt-teapot 512 384 $T --reference $RT --mode pt --spp 32,48,64,128
rm -f $OUT/*.png $OUT/*.exr $OUT/*.csv
