#!/bin/bash
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null 2>&1; done; ldconfig
cd .gpu
nvidia-smi --query-gpu=name --format=csv,noheader
S="--scenes scenes --references references --repeats 40 --throughput-spp 64 --time-budget 0.5"
timeout 200 ./bench_wgpu $S --out $OUT/cap0 > $OUT/cap0.txt 2> $OUT/cap0.log; grep -E "^(cornell|conference)" $OUT/cap0.txt | grep " d8 "
timeout 200 ./bench_wgpu $S --stack-cap 16 --out $OUT/cap16 > $OUT/cap16.txt 2> $OUT/cap16.log; grep -E "^(cornell|conference)" $OUT/cap16.txt | grep " d8 "
