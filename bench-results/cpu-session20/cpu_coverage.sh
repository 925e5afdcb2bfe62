#!/bin/bash
# Session 20 (CPU): one coverage pass with smaller blocks against the defaults (2 passes, 4-texel blocks).
# Run from the repo root after `cargo build --release -p candela-cli`; outputs beside this script.
set -u
O=bench-results/cpu-session20
C=target/release/candela
T=../shared/scenes/cornell-teapot/cornell-teapot.obj
R5=../shared/references/cornell-teapot/512x384/reference.exr
R10=../shared/references/cornell-teapot/1024x768/reference.exr
for cfg in "4 2" "4 1" "2 1" "3 1" "2 2"; do
  set -- $cfg; n=b$1c$2
  $C render $T --width 512 --height 384 --min-spp 16 --max-spp 16 --coverage-block $1 --coverage-passes $2 -o /tmp/c.exr --stats $O/$n-512-stats.json -q
  $C bench $T --width 512 --height 384 --reference $R5 --coverage-block $1 --coverage-passes $2 --spp 2,4,16 -o $O/$n-512 > $O/$n-512.log 2>&1
done
for cfg in "4 2" "2 1"; do
  set -- $cfg; n=b$1c$2
  $C bench $T --width 1024 --height 768 --reference $R10 --coverage-block $1 --coverage-passes $2 --spp 2,4,8 -o $O/$n-1024 > $O/$n-1024.log 2>&1
  $C render -o /tmp/rc.png --max-spp 256 --coverage-block $1 --coverage-passes $2 --stats $O/$n-readme-stats.json -q
done
rm -f $O/*.png
