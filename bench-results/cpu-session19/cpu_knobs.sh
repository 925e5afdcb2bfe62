#!/bin/bash
# Session 19, CPU: hybrid cornell-teapot 512x384 time to error with fewer gather rays a record and fewer coverage passes.
set -u
D=bench-results/cpu-session19; B=target/release/candela
S=../shared/scenes; R=../shared/references
T=$S/cornell-teapot/cornell-teapot.obj
run() { n=$1; shift; $B bench --backend cpu "$@" -o $D/$n > $D/$n.log 2>&1; echo "== $n $*" | sed -E 's/\.\.\/[^ ]*//g'; grep -E "^spp|time to" $D/$n.log | sed -E 's/\(estimated [^)]*\)//'; }
for k in "--gather-strata 4x8" "--gather-strata 8x8" "--coverage-passes 0" "--coverage-passes 1"; do
  n=hy512$(echo $k | tr -d ' -')
  run $n --width 512 --height 384 $T --reference $R/cornell-teapot/512x384/reference.exr --mode hybrid $k --spp 2,4,8,16
done
