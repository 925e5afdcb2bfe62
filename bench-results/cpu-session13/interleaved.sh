#!/bin/bash
# Session 13: wall time of one cornell-teapot hybrid render (512x384, 8 spp, defaults; and the
# cheap cache) with the build before the thin-gap fix (OLD, commit f755e00) and after (NEW),
# interleaved three times because this 2-core machine is noisy. Run from the repo root with
# OLD=path/to/old/candela (e.g. a worktree of f755e00 built with cargo build --release -p candela-cli).
cd "$(dirname "$0")/../.."
T=../shared/scenes/cornell-teapot/cornell-teapot.obj
NEW=./target/release/candela
OLD=${OLD:?set OLD to the f755e00 build of candela}
for i in 1 2 3; do
  for b in OLD NEW; do
    bin=${!b}
    for flags in "" "--gather-rounds 1 --coverage-passes 0"; do
      $bin render $T --mode hybrid --width 512 --height 384 --min-spp 8 --max-spp 8 $flags \
        --stats /tmp/il.json -o /tmp/il.exr > /dev/null 2>&1
      python3 -c "import json; d = json.load(open('/tmp/il.json')); print('$b run $i ${flags:-defaults}: time %.3f s (cache %.3f, passes %.3f), %d records, %d misses, %d rays' % (d['time_s'], d['cache_s'], d['render_s'] - d['cache_s'], d['cache_points'], d['cache_misses'], d['rays']))"
    done
  done
done
