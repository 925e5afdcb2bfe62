#!/bin/bash
# Session 19, call D (the same warm H100): the bias at 256 spp, hybrid defaults, cornell-teapot 512x384 and 1024x768
# (relMSE against the film's own estimate, printed in brackets).
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null 2>&1; done; ldconfig
cd .gpu
cat COMMIT
T=scenes/cornell-teapot/cornell-teapot.obj
RT=references/cornell-teapot/512x384/reference.exr; RT2=references/cornell-teapot/1024x768/reference.exr
run() { n=$1; shift 1; timeout 60 ./candela bench --backend wgpu --time-limit 20 "$@" -o $OUT/$n > $OUT/$n.log 2>&1; echo "== $n"; grep -E "^spp|time to" $OUT/$n.log; }
run bias512 --width 512 --height 384 $T --reference $RT --mode hybrid --spp 256
run bias1024 --width 1024 --height 768 $T --reference $RT2 --mode hybrid --spp 256
nvidia-smi --query-gpu=name,clocks.sm --format=csv,noheader
rm -f $OUT/*.png
