#!/bin/bash
# Session 16: time to error of hybrid (balanced, the default) and pt on the CPU (2 threads) at
# the stratified pixel sampler (24ed614): cornell-teapot 512x384 and 1024x768, conference 512x384.
S=../shared/scenes; R=../shared/references; C=${C:-target/release/candela}
B="$C bench --backend cpu --time-limit 600"
run() { n=$1; shift; echo "== $n $*"; $B "$@" -o /tmp/tte-$n 2>&1 | grep -E "^spp"; }
T=$S/cornell-teapot/cornell-teapot.obj; F=$S/conference/conference.obj
run hy512 $T --width 512 --height 384 --reference $R/cornell-teapot/512x384/reference.exr --mode hybrid --spp 2,4,6,8,16,64,256
run pt512 $T --width 512 --height 384 --reference $R/cornell-teapot/512x384/reference.exr --mode pt --spp 32,48,64,128
run hy1024 $T --width 1024 --height 768 --reference $R/cornell-teapot/1024x768/reference.exr --mode hybrid --spp 2,4,8
run pt1024 $T --width 1024 --height 768 --reference $R/cornell-teapot/1024x768/reference.exr --mode pt --spp 32,48,64
run hyconf $F --width 512 --height 384 --reference $R/conference/512x384/reference.exr --mode hybrid --spp 64,128,256
