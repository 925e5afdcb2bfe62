#!/bin/bash
# Session 15: what the balanced schedule saves a short render, without this machine's drift:
# cornell-teapot 512x384 hybrid renders of 4 and 8 spp, balanced (the default) and upfront
# interleaved three times; cache_s, render_s, gather rays and rays from --stats. Run from the repo
# root after `cargo build --release -p candela-cli`.
cd "$(dirname "$0")/../.."
T=../shared/scenes/cornell-teapot/cornell-teapot.obj
mkdir -p /tmp/cpu15
for rep in 1 2 3; do
  for spp in 4 8; do
    for sched in balanced upfront; do
      ./target/release/candela render $T --mode hybrid --width 512 --height 384 -q \
        --min-spp $spp --max-spp $spp --gather-refine $sched -o /tmp/cpu15/il.exr \
        --stats /tmp/cpu15/il.json
      python3 - "$rep" "$spp" "$sched" <<'PY'
import json, sys
s = json.load(open('/tmp/cpu15/il.json'))
print(f"rep {sys.argv[1]} spp {sys.argv[2]:>2} {sys.argv[3]:<8}: cache_s {s['cache_s']:.3f} "
      f"render_s {s['render_s']:.3f} gather_rays {s['cache_gather_rays']} rays {s['rays']} "
      f"refine_factor {s['cache_refine_factor']:.2f} error_estimate {s['error_estimate']:.3e}")
PY
    done
  done
done
