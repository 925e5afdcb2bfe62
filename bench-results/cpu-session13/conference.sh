#!/bin/bash
# Session 13: conference hybrid time to error and bias on the CPU backend after the thin-gap fix
# (pt is unchanged since session 12: bench-results/cpu-session12/conference.txt). Run from the
# repo root after `cargo build --release -p candela-cli`.
cd "$(dirname "$0")/../.."
T=../shared/scenes/conference/conference.obj; R=../shared/references/conference/512x384/reference.exr
B="./target/release/candela bench $T --reference $R --backend cpu --width 512 --height 384"
mkdir -p /tmp/cpu13
$B --mode hybrid --spp 128,256 --time-limit 600 -o /tmp/cpu13/conf-hy > /tmp/cpu13/conf-hy.log 2>&1
echo "== hybrid"; grep -E "^spp" /tmp/cpu13/conf-hy.log
