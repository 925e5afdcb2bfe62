#!/bin/bash
# Session 5, call C: hybrid and pt ladders (512x384) with the bench's warm-up; pt steady state at 1024x768.
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null 2>&1; done; ldconfig
cd .gpu
nvidia-smi --query-gpu=name --format=csv,noheader
T=scenes/cornell-teapot/cornell-teapot.obj; C=scenes/conference/conference.obj
RT=references/cornell-teapot/512x384/reference.exr; RC=references/conference/512x384/reference.exr
B="./candela bench --backend wgpu --width 512 --height 384 --time-limit 30"
run() { n=$1; shift; timeout 60 $B "$@" -o $OUT/$n > $OUT/$n.log 2>&1; echo "== $n"; grep -E "^warm|^spp" $OUT/$n.log | tail -10; }
run hy-teapot $T --reference $RT --mode hybrid --spp 1,2,4,8,16,64,256
run pt-teapot $T --reference $RT --mode pt --spp 16,32,64,128,256,512
run hy-conf $C --reference $RC --mode hybrid --spp 1,16,64,128,192,256,1024
run pt-conf $C --reference $RC --mode pt --spp 256,1024,2048
rm -f $OUT/*.png $OUT/*.exr
echo "== steady state pt, 1024x768"
for r in 1 2 3; do ./candela render $T --backend wgpu --width 1024 --height 768 --max-depth 8 --min-spp 1024 --max-spp 1024 --error 0.0001 --stats $OUT/st-t$r.json -q -o $OUT/s.png; grep -oE '"render_s": [0-9.]+' $OUT/st-t$r.json | awk -v r=$r '{printf "teapot d8 1024 spp run %s: %s s = %.1f M samples/s\n", r, $2, 1024*1024*768/$2/1e6}'; done
./candela render $C --backend wgpu --width 1024 --height 768 --max-depth 8 --min-spp 256 --max-spp 256 --error 0.0001 --stats $OUT/st-c.json -q -o $OUT/s.png; grep -oE '"render_s": [0-9.]+' $OUT/st-c.json | awk '{printf "conference d8 256 spp: %s s = %.1f M samples/s\n", $2, 256*1024*768/$2/1e6}'
rm -f $OUT/*.png
