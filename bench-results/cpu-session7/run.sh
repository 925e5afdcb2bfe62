#!/bin/bash
cd /work/main
T=../shared/scenes/cornell-teapot/cornell-teapot.obj; RT=../shared/references/cornell-teapot/512x384/reference.exr
B="./target/release/candela bench --backend cpu --width 512 --height 384 --time-limit 60 $T --reference $RT --mode hybrid"
run() { n=$1; shift; $B "$@" -o /tmp/cpu7/$n > /tmp/cpu7/$n.log 2>&1; echo "== $n $*"; grep -E "^spp" /tmp/cpu7/$n.log | tail -6; }
run A --spp 4,8,16
run B --spp 4,8,16 --gather-rounds 1 --coverage-passes 0
run C --spp 4,8,16 --gather-rounds 1 --coverage-passes 0 --gather-strata 4x16
run D --spp 4,8,16,32 --gather-rounds 1 --coverage-passes 0 --shadow-rays 1
run E --spp 4,8,16 --gather-rounds 1 --coverage-passes 0 --shadow-rays 2
run F --spp 4,8,16 --gather-rounds 1 --coverage-passes 1
