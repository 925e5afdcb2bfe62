#!/bin/bash
# Session 23, call C: dabcec4 (one bench host a ladder, its pool started before the timed renders).
# What a fresh 6.3 MB host buffer costs on the device machine (diag_alloc), then the cornell-teapot
# ladders of the defaults (three at 512x384, one at 1024x768) with pt beside them, the GPU kept busy
# between ladders.
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null 2>&1; done; ldconfig
cd .gpu
cat COMMIT; nproc; grep -m1 "model name" /proc/cpuinfo
./diag_alloc
T=scenes/cornell-teapot/cornell-teapot.obj
RT=references/cornell-teapot/512x384/reference.exr; RT2=references/cornell-teapot/1024x768/reference.exr
W5="--width 512 --height 384"; W10="--width 1024 --height 768"
timeout 30 ./candela bench --backend wgpu $W5 $T --reference $RT --mode pt --spp 64,64,64,64,64,64 -o $OUT/w > /dev/null 2>&1
nvidia-smi --query-gpu=name,clocks.sm --format=csv,noheader
run() { n=$1; shift 1; timeout 120 ./candela bench --backend wgpu --time-limit 30 "$@" -o $OUT/$n > $OUT/$n.log 2>&1; echo "== $n $*" | sed -E 's/scenes\/[^ ]*|references\/[^ ]*//g'; grep -E "^spp|time to|error" $OUT/$n.log | sed -E 's/\(estimated [^)]*\)//' | tail -6; }
run pt512 $W5 $T --reference $RT --mode pt --spp 32,48,64,128
for i in 1 2 3; do run hy512-$i $W5 $T --reference $RT --spp 2,4,8,16; done
run pt512-2 $W5 $T --reference $RT --mode pt --spp 32,48,64,128
run hy1024 $W10 $T --reference $RT2 --spp 2,4,8
run pt1024 $W10 $T --reference $RT2 --mode pt --spp 32,48,64,128
nvidia-smi --query-gpu=clocks.sm --format=csv,noheader
rm -f $OUT/w* $OUT/*.exr $OUT/*.png
cd $OUT && tar czf /tmp/all.tgz *.log *.csv && mv /tmp/all.tgz $OUT/all.tgz && rm -f *.log *.csv
