#!/bin/bash
# Session 9, call C (the last of the budget), at fd26f41: the host timeline of a cheap-cache hybrid
# render (cornell-teapot 512x384), then hybrid against pt at 1024x768.
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null 2>&1; done; ldconfig
cd .gpu
nvidia-smi --query-gpu=name --format=csv,noheader
T=scenes/cornell-teapot/cornell-teapot.obj; RT2=references/cornell-teapot/1024x768/reference.exr
B2="./candela bench --backend wgpu --width 1024 --height 768 --time-limit 8"
run2() { n=$1; shift; timeout 15 $B2 "$@" -o $OUT/$n > $OUT/$n.log 2>&1; echo "== $n"; grep -E "^spp|cache" $OUT/$n.log | tail -6; }
echo "== host trace cheap"; timeout 30 ./profile_cache --scenes scenes --scene cornell-teapot --runs 1 --spp 4 --gather-rounds 1 --coverage-passes 0 --host-trace $OUT/ht-cheap.csv > $OUT/ht-cheap.txt 2>&1; grep -vE "^    (Gather|Trace|GBuffer|Upload)" $OUT/ht-cheap.txt | tail -40
run2 hy-teapot-1024-cheap $T --reference $RT2 --mode hybrid --spp 1,2,4,8 --gather-rounds 1 --coverage-passes 0
run2 pt-teapot-1024 $T --reference $RT2 --mode pt --spp 32,64,128
run2 hy-teapot-1024 $T --reference $RT2 --mode hybrid --spp 1,2,4,8
rm -f $OUT/*.png $OUT/*.exr
