#!/bin/bash
# Session 21, call B: the bounce loop's tail hand-over (--tail-lanes) for hybrid passes, whose live paths drop
# from 393k to ~3k after the first bounce (lane_census): is the one-thread-a-path tail kernel (bounce_finish_hybrid)
# the first pass's latency? New defaults (--coverage-passes 1 --coverage-block 2, given explicitly to ed5a481's
# binary) and the cheapest cache, at tail lanes 0 (no tail kernel), 4096, 65536 (default) and 262144; pt for the ratios.
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null 2>&1; done; ldconfig
cd .gpu
cat COMMIT
T=scenes/cornell-teapot/cornell-teapot.obj; C=scenes/conference/conference.obj
RT=references/cornell-teapot/512x384/reference.exr; RT2=references/cornell-teapot/1024x768/reference.exr
RC=references/conference/512x384/reference.exr
W5="--width 512 --height 384"; W10="--width 1024 --height 768"
timeout 20 ./candela-new bench --backend wgpu $W5 $T --reference $RT --mode pt --spp 64,64,64 -o $OUT/w > /dev/null 2>&1
nvidia-smi --query-gpu=name,clocks.sm --format=csv,noheader
run() { n=$1; shift 1; timeout 60 ./candela-new bench --backend wgpu --time-limit 20 "$@" -o $OUT/$n > $OUT/$n.log 2>&1; echo "== $n $*" | sed -E 's/scenes\/[^ ]*|references\/[^ ]*//g'; grep -E "^spp|time to" $OUT/$n.log | sed -E 's/\(estimated [^)]*\)//' | tail -8; }
H="--mode hybrid --coverage-passes 1 --coverage-block 2"; CH="--mode hybrid --cache-scale 2 --gather-rounds 1 --coverage-passes 0"
run pt512 $W5 $T --reference $RT --mode pt --spp 32,48,64,128
for tl in 0 4096 65536 262144; do
  run hy512-tl$tl $W5 $T --reference $RT $H --tail-lanes $tl --spp 2,4,8,16
  run ch512-tl$tl $W5 $T --reference $RT $CH --tail-lanes $tl --spp 2,4,8,16
done
run pt512-tl0 $W5 $T --reference $RT --mode pt --tail-lanes 0 --spp 32,48,64,128
run hy512-tl0-2 $W5 $T --reference $RT $H --tail-lanes 0 --spp 2,4,8,16
run hy512-tl65536-2 $W5 $T --reference $RT $H --spp 2,4,8,16
run pt1024 $W10 $T --reference $RT2 --mode pt --spp 32,48,64,128
run hy1024-tl0 $W10 $T --reference $RT2 $H --tail-lanes 0 --spp 2,4,8
run hy1024-tl65536 $W10 $T --reference $RT2 $H --spp 2,4,8
run hyconf-tl0 $W5 $C --reference $RC $H --tail-lanes 0 --spp 64,128,256
run hyconf-tl65536 $W5 $C --reference $RC $H --spp 64,128,256
for tl in 0 65536; do
  timeout 60 ./profile_cache --scenes scenes --scene cornell-teapot --runs 3 $W5 --spp 2 --gather-rounds 1 --coverage-passes 0 --cache-scale 2 --tail-lanes $tl --calls --host-trace $OUT/ht-cheap-tl$tl.csv > $OUT/pc-cheap-tl$tl.txt 2>&1; grep -E "cache phase|steps:|render |GPU time" $OUT/pc-cheap-tl$tl.txt
done
nvidia-smi --query-gpu=clocks.sm --format=csv,noheader
rm -f $OUT/w* $OUT/*.exr $OUT/*.png
cd $OUT && tar czf /tmp/all.tgz *.log *.csv *.txt && mv /tmp/all.tgz $OUT/all.tgz && rm -f *.log *.csv *.txt
