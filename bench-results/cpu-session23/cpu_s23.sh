#!/bin/bash
# Session 23, CPU: the README's render command and the cornell-teapot hybrid ladders with the host steps on a
# rayon pool (this machine, 2 threads). Run from the repo root after `cargo build --release`.
set -u
O=bench-results/cpu-session23
C=target/release/candela
S=../shared/scenes/cornell-teapot/cornell-teapot.obj
R=../shared/references/cornell-teapot
lscpu | grep "Model name"; git rev-parse --short HEAD
/usr/bin/time -f "%e s wall" $C render -o $O/readme.png --max-spp 256 --stats $O/readme-stats.json 2>&1 | tail -3
$C bench $S --reference $R/512x384/reference.exr --backend cpu --width 512 --height 384 --spp 2,4,8,16 -o $O/hy512 > $O/hy512.log 2>&1
grep -E "^spp|time to" $O/hy512.log
$C bench $S --reference $R/1024x768/reference.exr --backend cpu --width 1024 --height 768 --spp 2,4,8 -o $O/hy1024 > $O/hy1024.log 2>&1
grep -E "^spp|time to" $O/hy1024.log
rm -f $O/*.png
