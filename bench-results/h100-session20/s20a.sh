#!/bin/bash
# Session 20, call A (a device budget of ≈ 4 minutes): does any cache setting reach 3× at cornell-teapot 512×384 on the GPU?
# pt and hybrid (defaults) twice, then the cheap cache knobs combined with a cache placed at scale 2; the cheapest with a 256-spp rung for its bias.
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null 2>&1; done; ldconfig
cd .gpu
cat COMMIT
T=scenes/cornell-teapot/cornell-teapot.obj
RT=references/cornell-teapot/512x384/reference.exr
W="--width 512 --height 384"
timeout 20 ./candela bench --backend wgpu $W $T --reference $RT --mode pt --spp 64,64,64 -o $OUT/w > /dev/null 2>&1
nvidia-smi --query-gpu=name,clocks.sm --format=csv,noheader
run() { n=$1; shift 1; timeout 40 ./candela bench --backend wgpu --time-limit 20 $W $T --reference $RT "$@" -o $OUT/$n > $OUT/$n.log 2>&1; echo "== $n $*"; grep -E "^spp|time to" $OUT/$n.log | sed -E 's/\(estimated [^)]*\)//' | tail -8; }
H="--mode hybrid"
CHEAP="--gather-rounds 1 --coverage-passes 0"
for i in 1 2; do
  run pt512-$i --mode pt --spp 32,48,64,128
  run hy512-$i $H --spp 2,4,8,16
done
run cheap $H $CHEAP --spp 2,4,8,16
run cs2-cheap $H --cache-scale 2 $CHEAP --spp 2,4,8,16,256
run cs2-cov1 $H --cache-scale 2 --coverage-passes 1 --spp 2,4,8,16
run cs2-r1 $H --cache-scale 2 --gather-rounds 1 --spp 2,4,8,16
run cs2-4x8-cheap $H --cache-scale 2 --gather-strata 4x8 $CHEAP --spp 2,4,8,16,256
run cs3-cheap $H --cache-scale 3 $CHEAP --spp 2,4,8,16
nvidia-smi --query-gpu=clocks.sm --format=csv,noheader
rm -f $OUT/w* $OUT/*.exr $OUT/*.png
