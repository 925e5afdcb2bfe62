#!/bin/bash
# Session 14, call A (about three minutes): s11b.sh (megakernel against default, cheap cache
# phase, cornell-teapot 512x384 and 1024x768) and then the H100 bias after session 13's
# plane test: 256-spp hybrid renders of cornell-teapot (seeds 1, 2) and conference.
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null 2>&1; done; ldconfig
bash .gpu/s11b.sh
cd .gpu
T=scenes/cornell-teapot/cornell-teapot.obj; C=scenes/conference/conference.obj
RT=references/cornell-teapot/512x384/reference.exr; RC=references/conference/512x384/reference.exr
B="./candela bench --backend wgpu --width 512 --height 384 --time-limit 20"
run() { n=$1; shift; timeout 30 $B "$@" -o $OUT/$n > $OUT/$n.log 2>&1; echo "== $n"; grep -E "^spp|time to|cache" $OUT/$n.log | tail -8; }
run hy-teapot $T --reference $RT --mode hybrid --spp 2,4,8,16,256 --seeds 2
run pt-teapot-256 $T --reference $RT --mode pt --spp 256
run hy-conf $C --reference $RC --mode hybrid --spp 64,128,256
run pt-conf $C --reference $RC --mode pt --spp 512,1024
rm -f $OUT/*.png $OUT/*.exr
