#!/bin/bash
# Session 23, call E: ac04be4. The cache phase's host steps on the device machine's 16 cores, serial against
# the rayon pool (bench_cache_host: CPU-backend G-buffer and gathers of cornell-teapot at 512x384), and the
# profile_cache timeline of the defaults at 2 spp.
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null 2>&1; done; ldconfig
cd .gpu
cat COMMIT; nproc; grep -m1 "model name" /proc/cpuinfo
T=scenes/cornell-teapot/cornell-teapot.obj
for t in 16 4; do timeout 120 ./bench_cache_host $T --width 512 --height 384 --threads $t; done
timeout 30 ./candela bench --backend wgpu --width 512 --height 384 $T --reference references/cornell-teapot/512x384/reference.exr --mode pt --spp 64,64,64,64,64,64 -o $OUT/w > /dev/null 2>&1
timeout 60 ./profile_cache --scenes scenes --scene cornell-teapot --runs 3 --width 512 --height 384 --spp 16 --host-trace $OUT/ht-512-16.txt > $OUT/pc-512-16.txt 2>&1
grep -E "cache phase [0-9]|steps:|render |from [0-9]" $OUT/pc-512-16.txt
rm -f $OUT/w*
