#!/bin/bash
# Session 22, call B (878bd1f's binaries): what a hybrid pass's fixed time is made of at cornell-teapot
# 512x384. profile_cache renders after the cache phase; "render" is the median of 3 runs. One pass (2 spp)
# against two (the hold's 2 + 14), with and without the balanced refinement (--gather-rounds 1, no hold:
# one pass of 16), and the bounces recorded per submission before the tail kernel may start (--bounce-chunk).
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null 2>&1; done; ldconfig
cd .gpu
cat COMMIT
W5="--width 512 --height 384"
P="./profile_cache --scenes scenes --scene cornell-teapot --runs 3 $W5"
timeout 20 ./candela bench --backend wgpu $W5 scenes/cornell-teapot/cornell-teapot.obj --mode pt --spp 64,64,64 -o $OUT/w > /dev/null 2>&1
nvidia-smi --query-gpu=name,clocks.sm --format=csv,noheader
pc() { n=$1; shift 1; timeout 60 $P "$@" --host-trace $OUT/ht-$n.csv > $OUT/pc-$n.txt 2>&1; echo "== $n $*"; grep -E "cache phase [0-9]|render |GPU time of the passes|ms from" $OUT/pc-$n.txt; }
pc d2 --spp 2
pc d16 --spp 16
pc r1-2 --spp 2 --gather-rounds 1
pc r1-16 --spp 16 --gather-rounds 1
pc d16-bc2 --spp 16 --bounce-chunk 2
pc d16-bc8 --spp 16 --bounce-chunk 8
pc d16-calls --spp 16 --calls
nvidia-smi --query-gpu=clocks.sm --format=csv,noheader
rm -f $OUT/w*
cd $OUT && tar czf /tmp/all.tgz *.csv *.txt && mv /tmp/all.tgz $OUT/all.tgz && rm -f *.csv *.txt
