#!/bin/bash
cd /work/main
T=../shared/scenes/cornell-teapot/cornell-teapot.obj; RT=../shared/references/cornell-teapot/1024x768/reference.exr
B="./target/release/candela bench --backend cpu --width 1024 --height 768 --time-limit 200 $T --reference $RT"
run() { n=$1; shift; $B "$@" -o /tmp/cpu7/$n > /tmp/cpu7/$n.log 2>&1; echo "== $n $*"; grep -E "^spp" /tmp/cpu7/$n.log | tail -6; }
run hy1024 --mode hybrid --spp 1,2,4
run hy1024-cheap --mode hybrid --spp 1,2,4 --gather-rounds 1 --coverage-passes 0
