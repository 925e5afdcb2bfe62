#!/bin/bash
# Session 12: conference time to error on the CPU backend, hybrid then pt, one after the other
# (nothing else running). Run from the repo root after `cargo build --release -p candela-cli`.
cd "$(dirname "$0")/../.."
T=../shared/scenes/conference/conference.obj; R=../shared/references/conference/512x384/reference.exr
B="./target/release/candela bench $T --reference $R --backend cpu --width 512 --height 384"
mkdir -p /tmp/cpu12
$B --mode hybrid --spp 128,256 --time-limit 600 -o /tmp/cpu12/conf-hy > /tmp/cpu12/conf-hy.log 2>&1
echo "== hybrid"; grep -E "^spp" /tmp/cpu12/conf-hy.log
$B --mode pt --spp 1100 --time-limit 1200 -o /tmp/cpu12/conf-pt > /tmp/cpu12/conf-pt.log 2>&1
echo "== pt"; grep -E "^spp" /tmp/cpu12/conf-pt.log
