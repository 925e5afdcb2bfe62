#!/bin/bash
cd /work/main
T=../shared/scenes/cornell-teapot/cornell-teapot.obj; RT=../shared/references/cornell-teapot/512x384/reference.exr
B="./target/release/candela bench --backend cpu --width 512 --height 384 --time-limit 60 $T --reference $RT"
run() { n=$1; shift; $B "$@" -o /tmp/cpu7/$n > /tmp/cpu7/$n.log 2>&1; echo "== $n $*"; grep -E "^spp" /tmp/cpu7/$n.log | tail -6; }
run pt512 --mode pt --spp 32,64,128
run A2 --mode hybrid --spp 2,4,8
