#!/bin/bash
# Session 21, CPU: the new cache defaults (one coverage pass of 2x2 blocks) on this machine: the README's render
# command, and cornell-teapot 1024x768's bias at 256 spp. Run from the repo root.
set -u
O=bench-results/cpu-session21
C=target/release/candela
S=../shared/scenes/cornell-teapot/cornell-teapot.obj
R=../shared/references/cornell-teapot
lscpu | grep "Model name"; git rev-parse --short HEAD
/usr/bin/time -f "%e s wall" $C render -o $O/readme.png --max-spp 256 --stats $O/readme-stats.json 2>&1 | tail -3
$C bench $S --reference $R/1024x768/reference.exr --backend cpu --width 1024 --height 768 --spp 256 --time-limit 900 -o $O/bias1024 > $O/bias1024.log 2>&1
grep -E "^spp" $O/bias1024.log
