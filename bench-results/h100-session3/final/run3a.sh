#!/bin/bash
# Session 3 device run: baseline (f8fad55 binary) and new bench_wgpu on the same card, then
# the hybrid/pt ladders at 512x384 with several gather-strata counts, and two EXRs for error maps.
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null 2>&1; done; ldconfig
cd .gpu
nvidia-smi --query-gpu=name,driver_version --format=csv,noheader > $OUT/gpu.txt 2>&1
lscpu | grep "Model name" >> $OUT/gpu.txt
S="--scenes scenes --references references --repeats 40 --throughput-spp 64"
(timeout 150 ./bench_wgpu_old $S --out $OUT/old --time-budget 1 > $OUT/old_table.txt 2> $OUT/old_log.txt) || echo "old rc=$?" >> $OUT/old_table.txt
(timeout 400 ./bench_wgpu $S --out $OUT/new --time-budget 15 > $OUT/new_table.txt 2> $OUT/new_log.txt) || echo "new rc=$?" >> $OUT/new_table.txt
cat $OUT/gpu.txt; echo "== old"; cat $OUT/old_table.txt; echo "== new"; cat $OUT/new_table.txt
