#!/bin/bash
# Session 13: cornell-teapot time to error on the CPU backend after the thin-gap fix (20dfd82),
# pt against hybrid (defaults and the cheap cache), 512x384 and 1024x768. Run from the repo root
# after `cargo build --release -p candela-cli`; logs go to /tmp/cpu13.
cd "$(dirname "$0")/../.."
mkdir -p /tmp/cpu13
T=../shared/scenes/cornell-teapot/cornell-teapot.obj
R5=../shared/references/cornell-teapot/512x384/reference.exr
R10=../shared/references/cornell-teapot/1024x768/reference.exr
B5="./target/release/candela bench --backend cpu --width 512 --height 384 --time-limit 120 $T --reference $R5"
B10="./target/release/candela bench --backend cpu --width 1024 --height 768 --time-limit 200 $T --reference $R10"
CHEAP="--gather-rounds 1 --coverage-passes 0"
run() { n=$1; shift; "$@" -o /tmp/cpu13/$n > /tmp/cpu13/$n.log 2>&1; echo "== $n ${*:2}"; grep -E "^spp" /tmp/cpu13/$n.log | tail -6; }
run pt512 $B5 --mode pt --spp 32,64,128
run hy512 $B5 --mode hybrid --spp 2,4,8
run hy512-cheap $B5 --mode hybrid --spp 2,4,8,16 $CHEAP
run pt1024 $B10 --mode pt --spp 32,48,64
run hy1024 $B10 --mode hybrid --spp 1,2,4
run hy1024-cheap $B10 --mode hybrid --spp 1,2,4 $CHEAP
