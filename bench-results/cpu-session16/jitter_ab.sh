#!/bin/bash
# Session 16: the R2 pixel jitter (new) against independent jitter (old, 05a37cf), CPU, 2 threads,
# cornell-teapot 512x384, hybrid 2/4/8/16 spp and pt 16/32/64 spp, seeds 1-3, old and new interleaved.
S=../shared/scenes/cornell-teapot/cornell-teapot.obj; R=../shared/references/cornell-teapot/512x384/reference.exr
OLD=${OLD:-/tmp/oldtarget/release/candela}; NEW=${NEW:-target/release/candela}
for mode in hybrid pt; do
  if [ $mode = hybrid ]; then L=2,4,8,16; else L=16,32,64; fi
  for b in OLD NEW; do
    echo "== $b $mode"
    ${!b} bench --backend cpu $S --width 512 --height 384 --reference $R --mode $mode --spp $L --seeds 3 -o /tmp/jab-$b-$mode 2>&1 | grep -E "^spp"
  done
done
