#!/bin/bash
# Session 11: CPU hybrid passes with the octree against the hashed grid (same image), pass time
# = render_s - cache_s from --stats, runs interleaved because this machine is noisy.
# Usage: bash bench-results/cpu-session11/lookup_passes.sh SCENE.obj SPP RUNS > OUT.txt
set -u
S=$1; SPP=$2; RUNS=$3
for i in $(seq 1 $RUNS); do
  for L in grid octree; do
    ./target/release/candela render $S --width 512 --height 384 --backend cpu --mode hybrid \
      --lookup $L --min-spp $SPP --max-spp $SPP --stats /tmp/lk-$L.json -o /tmp/lk-$L.exr >/dev/null 2>&1
    python3 -c "
import json; d = json.load(open('/tmp/lk-$L.json'))
print('$L run $i: render_s %.3f cache_s %.3f passes %.3f s, records_s %.3f, coverage_s %.3f, misses %d' % (d['render_s'], d['cache_s'], d['render_s'] - d['cache_s'], d['cache_records_s'], d['cache_coverage_s'], d['cache_misses']))"
  done
done
cmp /tmp/lk-grid.exr /tmp/lk-octree.exr && echo "images identical"
