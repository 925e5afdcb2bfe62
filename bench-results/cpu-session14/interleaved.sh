#!/bin/bash
# Session 14: the cost of the cache-noise bookkeeping (6a91e13): one 8-spp hybrid render of
# cornell-teapot at 512x384 (defaults), the build before it (OLD=<candela binary of 7ced34c>)
# and this one interleaved three times, CPU backend. Run from the repo root.
cd "$(dirname "$0")/../.."
T=../shared/scenes/cornell-teapot/cornell-teapot.obj
for i in 1 2 3; do
  for b in "$OLD" ./target/release/candela; do
    /usr/bin/time -f "%e s wall" $b render $T --backend cpu --mode hybrid --width 512 --height 384 \
      --min-spp 8 --max-spp 8 --stats /tmp/cpu14-stats.json -o /tmp/cpu14-il.exr 2>&1 | grep -E "wall"
    echo "$b: $(grep -oE '"(rays|render_s|cache_s)": [0-9.e+-]+' /tmp/cpu14-stats.json | tr '\n' ' ')"
  done
done
