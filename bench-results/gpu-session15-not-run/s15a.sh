#!/bin/bash
# Session 15, call A (about five minutes): the balanced gather refinement (cd12c7e) against the
# upfront one on the H100, time to error of hybrid and pt, cornell-teapot 512x384 and 1024x768
# and conference 512x384; then session 11's megakernel questions (s11b.sh) if time is left.
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null 2>&1; done; ldconfig
cd .gpu
nvidia-smi --query-gpu=name --format=csv,noheader
T=scenes/cornell-teapot/cornell-teapot.obj; C=scenes/conference/conference.obj
RT=references/cornell-teapot/512x384/reference.exr; RT2=references/cornell-teapot/1024x768/reference.exr
RC=references/conference/512x384/reference.exr
B="./candela bench --backend wgpu --width 512 --height 384 --time-limit 20"
B2="./candela bench --backend wgpu --width 1024 --height 768 --time-limit 20"
run() { n=$1; shift; timeout 40 "$@" -o $OUT/$n > $OUT/$n.log 2>&1; echo "== $n"; grep -E "^spp|time to|refinement" $OUT/$n.log | tail -9; }
UP="--gather-refine upfront"
run hy-teapot $B $T --reference $RT --mode hybrid --spp 2,4,8,16,64,256
run up-teapot $B $T --reference $RT --mode hybrid --spp 2,4,8,16,64,256 $UP
run pt-teapot $B $T --reference $RT --mode pt --spp 32,48,64,128,256
run hy-teapot2 $B2 $T --reference $RT2 --mode hybrid --spp 2,4,8,16
run up-teapot2 $B2 $T --reference $RT2 --mode hybrid --spp 2,4,8,16 $UP
run pt-teapot2 $B2 $T --reference $RT2 --mode pt --spp 32,64,128,256
run hy-conf $B $C --reference $RC --mode hybrid --spp 64,128,256
run up-conf $B $C --reference $RC --mode hybrid --spp 64,128,256 $UP
run pt-conf $B $C --reference $RC --mode pt --spp 512,1024
rm -f $OUT/*.png $OUT/*.exr
cd ..
timeout 150 bash .gpu/s11b.sh
