#!/bin/bash
# Session 19, CPU (this machine's 2 threads): hybrid time to error at the final commit of session 18's work,
# cornell-teapot 1024x768 at --cache-scale auto (2 here) and 1, and 512x384 (auto = 1); conference 512x384.
# Run from the repo root after `cargo build --release -p candela-cli`; writes beside this script.
set -u
D=bench-results/cpu-session19; B=target/release/candela
S=../shared/scenes; R=../shared/references
T=$S/cornell-teapot/cornell-teapot.obj; C=$S/conference/conference.obj
git log --oneline -1
run() { n=$1; shift; $B bench --backend cpu "$@" -o $D/$n > $D/$n.log 2>&1; echo "== $n"; grep -E "^spp|time to" $D/$n.log | sed -E 's/\(estimated [^)]*\)//'; }
run hy1024-auto --width 1024 --height 768 $T --reference $R/cornell-teapot/1024x768/reference.exr --mode hybrid --spp 2,4,8
run hy1024-cs1 --width 1024 --height 768 $T --reference $R/cornell-teapot/1024x768/reference.exr --mode hybrid --cache-scale 1 --spp 2,4,8
run hy512 --width 512 --height 384 $T --reference $R/cornell-teapot/512x384/reference.exr --mode hybrid --spp 2,4,8
run hyconf --width 512 --height 384 $C --reference $R/conference/512x384/reference.exr --mode hybrid --spp 64,128,256
# pt, the same day (run after the hybrid ladders above)
run pt512 --width 512 --height 384 $T --reference $R/cornell-teapot/512x384/reference.exr --mode pt --spp 32,64
run pt1024 --width 1024 --height 768 $T --reference $R/cornell-teapot/1024x768/reference.exr --mode pt --spp 32,64
