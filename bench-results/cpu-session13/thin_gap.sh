#!/bin/bash
# Session 13: the hybrid mode's bias on cornell-teapot at 512x384 before and after the thin-gap
# fix (plane test, 1-footprint silhouettes, coverage records clamped). Two 256-spp hybrid renders
# with independent seeds per build and one pt pair, split by error_map into noise and bias.
# Run from the repo root with the build to measure in target/release (cargo build --release -p
# candela-cli -p candela-examples --bin error_map); TAG names the build (old / new).
cd "$(dirname "$0")/../.."
T=../shared/scenes/cornell-teapot/cornell-teapot.obj
R=../shared/references/cornell-teapot/512x384/reference.exr
TAG=${TAG:-new}
MODE=${MODE:-hybrid}
for s in 1 2; do
  ./target/release/candela render $T --mode $MODE --width 512 --height 384 --min-spp 256 \
    --max-spp 256 --seed $s --stats /tmp/$TAG$s.json -o /tmp/$TAG$s.exr 2>&1 | tail -1
done
./target/release/error_map /tmp/${TAG}1.exr $R --second /tmp/${TAG}2.exr
./target/release/error_map /tmp/${TAG}1.exr $R --block 1 | sed -n 9,20p
for s in 1 2; do
  python3 -c "import json; d = json.load(open('/tmp/$TAG$s.json')); print('$TAG$s', {k: d[k] for k in ('cache_points', 'cache_misses', 'cache_hits', 'rays', 'error_estimate')})"
done
