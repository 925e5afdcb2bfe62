#!/bin/bash
# Session 19, CPU: 64 rays a round (8x8) with up to 16 rounds, against the defaults
# (8x16, 8 rounds): time to error on conference and cornell-teapot, and the bias at 256 spp (relMSE against
# the film's own estimate, which the bench prints in brackets).
set -u
D=bench-results/cpu-session19; B=target/release/candela
S=../shared/scenes; R=../shared/references
T=$S/cornell-teapot/cornell-teapot.obj; C=$S/conference/conference.obj
run() { n=$1; shift; $B bench --backend cpu "$@" -o $D/$n > $D/$n.log 2>&1; echo "== $n $*" | sed -E 's/\.\.\/[^ ]*//g'; grep -E "^spp|time to" $D/$n.log; }
K="--gather-strata 8x8 --gather-rounds 16"
run conf-8x8 --width 512 --height 384 $C --reference $R/conference/512x384/reference.exr --mode hybrid $K --spp 64,128,256
run hy1024-8x8 --width 1024 --height 768 $T --reference $R/cornell-teapot/1024x768/reference.exr --mode hybrid $K --spp 2,4,8


