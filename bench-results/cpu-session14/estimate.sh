#!/bin/bash
# Session 14: the hybrid error estimate with the cache's frozen noise (6a91e13) against the
# measured relMSE, cornell-teapot and conference at 512x384, CPU backend. With OLD=<candela
# binary of 7ced34c> the same ladders run on the build before it (the images are the same bit
# for bit, so only the estimate differs). Run from the repo root after
# `cargo build --release -p candela-cli`; logs go to /tmp/cpu14.
cd "$(dirname "$0")/../.."
mkdir -p /tmp/cpu14
T=../shared/scenes/cornell-teapot/cornell-teapot.obj; C=../shared/scenes/conference/conference.obj
RT=../shared/references/cornell-teapot/512x384/reference.exr; RC=../shared/references/conference/512x384/reference.exr
NEW=./target/release/candela
run() { n=$1; bin=$2; shift 2; $bin bench --backend cpu --width 512 --height 384 "$@" -o /tmp/cpu14/$n > /tmp/cpu14/$n.log 2>&1; echo "== $n"; grep -E "^spp" /tmp/cpu14/$n.log; }
if [ -z "${ONLY_OLD:-}" ]; then
  run teapot-new $NEW $T --reference $RT --mode hybrid --spp 2,8,32,128,256
  run conference-new $NEW $C --reference $RC --mode hybrid --spp 128,256
fi
if [ -n "${OLD:-}" ]; then
  run teapot-old $OLD $T --reference $RT --mode hybrid --spp 2,8,32,128,256
  run conference-old $OLD $C --reference $RC --mode hybrid --spp 128,256
fi
true
