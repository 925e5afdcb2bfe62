#!/bin/bash
# Session 17, call A (about two minutes): where the hybrid render of cornell-teapot at 1024x768
# spends its time on the H100 (defaults, and --gather-rounds 1 --coverage-passes 0), against pt.
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null 2>&1; done; ldconfig
cd .gpu
cat COMMIT; nvidia-smi --query-gpu=name --format=csv,noheader
P="./profile_cache --scenes scenes --scene cornell-teapot --runs 3 --width 1024 --height 768"
pc() { n=$1; shift; timeout 60 $P "$@" --calls --host-trace $OUT/ht-$n.csv > $OUT/pc-$n.txt 2>&1; echo "== pc $n $*"; grep -E "cache phase [0-9]|steps|render |pass calls|from|GPU time|calls " $OUT/pc-$n.txt; }
pc default --spp 4
pc cheap --spp 4 --gather-rounds 1 --coverage-passes 0
pc cov0 --spp 4 --coverage-passes 0
pc pt --spp 64 --pt
