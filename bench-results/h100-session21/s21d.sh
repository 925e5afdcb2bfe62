#!/bin/bash
# Session 21, call D: the new defaults (one coverage pass of 2x2 blocks, 75a82ff's own binary, no cache flags)
# against pt: cornell-teapot 512x384 and 1024x768 (ladders twice, a 256-spp rung each for the bias), conference
# 512x384 (hybrid ladder and pt to 1e-3 at 1024 and 1280 spp).
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null 2>&1; done; ldconfig
cd .gpu
cat COMMIT
T=scenes/cornell-teapot/cornell-teapot.obj; C=scenes/conference/conference.obj
RT=references/cornell-teapot/512x384/reference.exr; RT2=references/cornell-teapot/1024x768/reference.exr
RC=references/conference/512x384/reference.exr
W5="--width 512 --height 384"; W10="--width 1024 --height 768"
timeout 20 ./candela bench --backend wgpu $W5 $T --reference $RT --mode pt --spp 64,64,64 -o $OUT/w > /dev/null 2>&1
nvidia-smi --query-gpu=name,clocks.sm --format=csv,noheader
run() { n=$1; shift 1; timeout 90 ./candela bench --backend wgpu --time-limit 30 "$@" -o $OUT/$n > $OUT/$n.log 2>&1; echo "== $n $*" | sed -E 's/scenes\/[^ ]*|references\/[^ ]*//g'; grep -E "^spp|time to" $OUT/$n.log | sed -E 's/\(estimated [^)]*\)//' | tail -8; }
run pt512 $W5 $T --reference $RT --mode pt --spp 32,48,64,128
for i in 1 2; do run hy512-$i $W5 $T --reference $RT --spp 2,4,8,16; done
run bias512 $W5 $T --reference $RT --spp 256
run pt1024 $W10 $T --reference $RT2 --mode pt --spp 32,48,64,128
for i in 1 2; do run hy1024-$i $W10 $T --reference $RT2 --spp 2,4,8; done
run bias1024 $W10 $T --reference $RT2 --spp 256
run hyconf $W5 $C --reference $RC --spp 64,128,256
run ptconf $W5 $C --reference $RC --mode pt --spp 1024,1280
grep -h "spp 256" $OUT/bias512.log $OUT/bias1024.log $OUT/hyconf.log
nvidia-smi --query-gpu=clocks.sm --format=csv,noheader
rm -f $OUT/w* $OUT/*.exr $OUT/*.png
cd $OUT && tar czf /tmp/all.tgz *.log *.csv && mv /tmp/all.tgz $OUT/all.tgz && rm -f *.log *.csv
