#!/bin/bash
# Session 17: old (24ed614, .gpu/candela-old) against new (target/release/candela) on the CPU,
# hybrid defaults, cornell-teapot 512x384, interleaved twice.
T=../shared/scenes/cornell-teapot/cornell-teapot.obj; RT=../shared/references/cornell-teapot/512x384/reference.exr
for r in 1 2; do
  for b in .gpu/candela-old target/release/candela; do
    echo "== $b (round $r)"
    $b bench --backend cpu --width 512 --height 384 $T --reference $RT --mode hybrid --spp 2,4,8 -o /tmp/ab 2>&1 | grep -E "^spp|time to" | sed -E 's/\(estimated [^)]*\)//'
  done
done
