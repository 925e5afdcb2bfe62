#!/bin/bash
# Session 17: pt on the CPU, cornell-teapot 512x384, the new binary (same day as cpu_ab.sh).
T=../shared/scenes/cornell-teapot/cornell-teapot.obj; RT=../shared/references/cornell-teapot/512x384/reference.exr
target/release/candela bench --backend cpu --width 512 --height 384 $T --reference $RT --mode pt --spp 48,64,96 -o /tmp/pt 2>&1 | grep -E "^spp|time to" | sed -E 's/\(estimated [^)]*\)//'
