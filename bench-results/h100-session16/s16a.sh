#!/bin/bash
# Session 16, call A (about six minutes): what the default (balanced) hybrid render of
# cornell-teapot at 512x384 spends on the H100 (host timeline, per-call times, kernel times,
# lookup cost), then time to error of balanced, upfront and pt for cornell-teapot at 512x384 and
# 1024x768 and conference at 512x384 (s15a.sh's ladders), then session 11's s11b.sh.
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null 2>&1; done; ldconfig
cd .gpu
cat COMMIT; nvidia-smi --query-gpu=name --format=csv,noheader
P="./profile_cache --scenes scenes --scene cornell-teapot --runs 3"
echo "== pc default spp 4 (balanced)"
timeout 60 $P --spp 4 --calls --host-trace $OUT/ht-default.csv > $OUT/pc-default.txt 2>&1
grep -E "cache phase [0-9]|steps|render |pass calls|from|GPU time" $OUT/pc-default.txt
echo "== pc pt spp 64"
timeout 60 $P --spp 64 --pt --host-trace $OUT/ht-pt.csv > $OUT/pc-pt.txt 2>&1
grep -E "render |pass calls|from|GPU time" $OUT/pc-pt.txt
echo "== lookups"
timeout 60 ./profile_cache --scenes scenes --scene cornell-teapot --runs 1 --lookups > $OUT/pc-lookups.txt 2>&1
grep -iE "lookup|ray" $OUT/pc-lookups.txt | tail -8
cd ..
timeout 330 bash .gpu/s15a.sh 2>&1
