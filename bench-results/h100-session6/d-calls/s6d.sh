#!/bin/bash
# Session 6, call D: where the cornell-teapot gather time goes (per call; bounce chunk; depth).
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null 2>&1; done; ldconfig
cd .gpu
P="./profile_cache --scenes scenes --scene cornell-teapot --runs 3"
for v in "--calls" "--bounce-chunk 8" "--bounce-chunk 16" "--bounce-chunk 32" "--max-depth 8" "--max-depth 8 --bounce-chunk 8"; do
  n=$(echo "$v" | tr -d ' -'); echo "== $v"; timeout 60 $P $v > $OUT/pc-$n.txt 2> $OUT/pc-$n.log; grep -v "^cache phase" $OUT/pc-$n.txt
done
