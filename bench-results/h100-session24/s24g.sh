#!/bin/bash
# Session 24, call G (the final code, `COMMIT`): bias renders at 256 spp of cornell-teapot
# 512x384 and 1024x768 and conference 512x384 with the defaults, and one ladder each of
# cornell-teapot 512x384 and conference with pt beside it.
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null 2>&1; done; ldconfig
cd .gpu
cat COMMIT; nproc; lscpu | grep "Model name"
gunzip -kf scenes/conference/conference.obj.gz
T=scenes/cornell-teapot/cornell-teapot.obj; C=scenes/conference/conference.obj
RT=references/cornell-teapot/512x384/reference.exr; RT2=references/cornell-teapot/1024x768/reference.exr
RC=references/conference/512x384/reference.exr
W5="--width 512 --height 384"; W10="--width 1024 --height 768"
timeout 30 ./candela bench --backend wgpu $W5 $T --reference $RT --mode pt --spp 64,64,64,64,64,64 -o $OUT/w > /dev/null 2>&1
nvidia-smi --query-gpu=name,clocks.sm --format=csv,noheader
run() { n=$1; shift 1; timeout 120 ./candela bench --backend wgpu --time-limit 30 "$@" -o $OUT/$n > $OUT/$n.log 2>&1; echo "== $n"; grep -E "^spp [0-9]" $OUT/$n.log | cut -c1-140; }
run warm $W5 $T --reference $RT --spp 2,4,8,16
run pt512 $W5 $T --reference $RT --mode pt --spp 32,48,64,128
run hy512 $W5 $T --reference $RT --spp 2,4,8,16
run bias512 $W5 $T --reference $RT --spp 256
run bias1024 $W10 $T --reference $RT2 --spp 256
run conf $W5 $C --reference $RC --spp 64,128,256
nvidia-smi --query-gpu=clocks.sm --format=csv,noheader
rm -f $OUT/w* $OUT/*.exr $OUT/*.png
cd $OUT && tar czf /tmp/all.tgz *.log *.csv && mv /tmp/all.tgz $OUT/all.tgz && rm -f *.log *.csv
