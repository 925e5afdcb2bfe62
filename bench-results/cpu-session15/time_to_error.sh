#!/bin/bash
# Session 15: the balanced gather refinement (cd12c7e, the new default) against the upfront one
# (--gather-refine upfront, the old default), hybrid time to error on the CPU backend, with pt
# beside them in the same hour: cornell-teapot 512x384 and 1024x768, conference 512x384. Run
# from the repo root after `cargo build --release -p candela-cli`; logs go to /tmp/cpu15.
cd "$(dirname "$0")/../.."
mkdir -p /tmp/cpu15
T=../shared/scenes/cornell-teapot/cornell-teapot.obj; C=../shared/scenes/conference/conference.obj
R5=../shared/references/cornell-teapot/512x384/reference.exr
R10=../shared/references/cornell-teapot/1024x768/reference.exr
RC=../shared/references/conference/512x384/reference.exr
B5="./target/release/candela bench --backend cpu --width 512 --height 384 --time-limit 300"
B10="./target/release/candela bench --backend cpu --width 1024 --height 768 --time-limit 300"
UP="--gather-refine upfront"
run() { n=$1; shift; "$@" -o /tmp/cpu15/$n > /tmp/cpu15/$n.log 2>&1; echo "== $n ${*:2}"; grep -E "^spp|refinement" /tmp/cpu15/$n.log | tail -9; }
run hy512 $B5 $T --reference $R5 --mode hybrid --spp 2,4,8,16,64,256
run up512 $B5 $T --reference $R5 --mode hybrid --spp 2,4,8,16,64,256 $UP
run pt512 $B5 $T --reference $R5 --mode pt --spp 32,64,128
run hy1024 $B10 $T --reference $R10 --mode hybrid --spp 2,4,8
run up1024 $B10 $T --reference $R10 --mode hybrid --spp 2,4,8 $UP
run pt1024 $B10 $T --reference $R10 --mode pt --spp 32,48,64
run hyconf $B5 $C --reference $RC --mode hybrid --spp 64,128,256
run upconf $B5 $C --reference $RC --mode hybrid --spp 64,128,256 $UP
