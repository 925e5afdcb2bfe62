#!/bin/bash
# Session 17, call B: is the default cache phase's slow first gather an order effect (GPU clocks)
# or the settings? cheap first, then default twice, then default with --tail-lanes 0.
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null 2>&1; done; ldconfig
cd .gpu
cat COMMIT; nvidia-smi --query-gpu=name,clocks.sm,clocks.max.sm --format=csv,noheader
P="./profile_cache --scenes scenes --scene cornell-teapot --runs 3 --width 1024 --height 768"
pc() { n=$1; shift; timeout 60 $P "$@" --calls > $OUT/pc-$n.txt 2>&1; echo "== pc $n $*"; grep -E "cache phase [0-9]|steps|render |GPU time|Gather |Trace " $OUT/pc-$n.txt; }
pc cheap --spp 4 --gather-rounds 1 --coverage-passes 0
nvidia-smi --query-gpu=clocks.sm --format=csv,noheader
pc default --spp 4
pc default2 --spp 4
pc tail0 --spp 4 --tail-lanes 0
pc cov1 --spp 4 --coverage-passes 1
