#!/bin/bash
# Session 6, call E: cornell-teapot hybrid with a cheaper cache phase (rounds, coverage passes).
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null 2>&1; done; ldconfig
cd .gpu
T=scenes/cornell-teapot/cornell-teapot.obj; RT=references/cornell-teapot/512x384/reference.exr
B="./candela bench --backend wgpu --width 512 --height 384 --time-limit 30 $T --reference $RT"
for v in "" "--gather-rounds 1" "--coverage-passes 1" "--gather-rounds 1 --coverage-passes 1" "--coverage-passes 0" "--gather-rounds 1 --coverage-passes 0"; do
  n=hy$(echo "$v" | tr -d ' -'); echo "== hybrid $v"
  timeout 40 $B --mode hybrid --spp 1,2,4,8,16,64,256 $v -o $OUT/$n > $OUT/$n.log 2>&1; grep -E "^spp" $OUT/$n.log | tail -8
  timeout 30 ./profile_cache --scenes scenes --scene cornell-teapot --runs 3 $v > $OUT/pc-$n.txt 2>&1; grep -E "cache phase [0-9]|steps" $OUT/pc-$n.txt
done
rm -f $OUT/*.png $OUT/*.exr $OUT/*.csv
