#!/bin/bash
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null 2>&1; done; ldconfig
cd .gpu
(timeout 200 ./bench_wgpu --scenes scenes --references references --out $OUT/bench --time-budget 6 --repeats 5 --throughput-spp 64 > $OUT/bench_table.txt 2> $OUT/bench_log.txt) || echo "bench_wgpu rc=$?" >> $OUT/bench_table.txt
cat $OUT/bench_table.txt
