#!/bin/bash
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null 2>&1; done; ldconfig
cd .gpu
nvidia-smi --query-gpu=name --format=csv,noheader
S="--scenes scenes --references references --repeats 40 --rays-only"
for t in 1; do timeout 200 ./bench_wgpu $S --out $OUT/rays$t > $OUT/rays$t.txt 2> $OUT/rays$t.log; cat $OUT/rays$t.txt; done
