#!/bin/bash
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null 2>&1; done; ldconfig
cd .gpu
nvidia-smi --query-gpu=name --format=csv,noheader
T=scenes/cornell-teapot/cornell-teapot.obj; C=scenes/conference/conference.obj
RT=references/cornell-teapot/512x384/reference.exr; RC=references/conference/512x384/reference.exr
B="./candela bench --backend wgpu --width 512 --height 384 --time-limit 30"
run() { n=$1; shift; timeout 60 $B "$@" -o $OUT/$n > $OUT/$n.log 2>&1; echo "== $n"; grep -E "^cache|^spp|spp ladder: time" $OUT/$n.log | tail -8; }
run pt-teapot $T --reference $RT --mode pt --spp 4,16,64,256,1024
run hy-teapot $T --reference $RT --mode hybrid --spp 1,4,16,64,256
run hy-teapot-off $T --reference $RT --mode hybrid --gather-error 0 --spp 1,4,16,64,256
run pt-conf $C --reference $RC --mode pt --spp 16,64,256,1024,4096
run hy-conf $C --reference $RC --mode hybrid --spp 1,4,16,64,256,1024
run hy-conf-e025 $C --reference $RC --mode hybrid --gather-error 0.025 --spp 1,4,16,64,256,1024
run hy-conf-e02 $C --reference $RC --mode hybrid --gather-error 0.02 --spp 1,4,16,64,256,1024
R="./candela render --backend wgpu --width 512 --height 384 --mode hybrid --min-spp 4 --max-spp 4"
for s in $T $C; do timeout 30 $R $s -o $OUT/x.exr 2>&1 | grep "^cache"; done
rm -f $OUT/*.png $OUT/*.exr
