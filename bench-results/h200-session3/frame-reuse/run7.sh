#!/bin/bash
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null 2>&1; done; ldconfig
cd .gpu
nvidia-smi --query-gpu=name --format=csv,noheader
timeout 150 ./bench_wgpu --scenes scenes --references references --repeats 10 --throughput-spp 64 --time-budget 0.3 --scene cornell-teapot --out $OUT/t > $OUT/t.txt 2> $OUT/t.log; grep -E "d8 step|GPU time by kernel, depth" $OUT/t.txt
