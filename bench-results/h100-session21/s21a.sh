#!/bin/bash
# Session 21, call A (s20b.sh without the old binary, plus two cache profiles): one coverage pass with 2-texel blocks against the defaults,
# cornell-teapot 512 and 1024, conference 512; pt for the ratios; then profile_cache of the defaults (4 spp) and of the cheapest cache (scale 2, one round, no coverage; 2 spp).
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null 2>&1; done; ldconfig
cd .gpu
cat COMMIT; nproc; lscpu | grep "Model name"
T=scenes/cornell-teapot/cornell-teapot.obj; C=scenes/conference/conference.obj
RT=references/cornell-teapot/512x384/reference.exr; RT2=references/cornell-teapot/1024x768/reference.exr
RC=references/conference/512x384/reference.exr
W5="--width 512 --height 384"; W10="--width 1024 --height 768"
timeout 20 ./candela-new bench --backend wgpu $W5 $T --reference $RT --mode pt --spp 64,64,64 -o $OUT/w > /dev/null 2>&1
nvidia-smi --query-gpu=name,clocks.sm --format=csv,noheader
run() { b=$1; n=$2; shift 2; timeout 60 ./$b bench --backend wgpu --time-limit 20 "$@" -o $OUT/$n > $OUT/$n.log 2>&1; echo "== $n ($b) $*" | sed -E 's/scenes\/[^ ]*|references\/[^ ]*//g'; grep -E "^spp|time to" $OUT/$n.log | sed -E 's/\(estimated [^)]*\)//' | tail -8; }
H="--mode hybrid"; B2="--coverage-passes 1 --coverage-block 2"
run candela-new pt512 $W5 $T --reference $RT --mode pt --spp 32,48,64,128
for i in 1 2; do
  run candela-new hy512-$i $W5 $T --reference $RT $H --spp 2,4,8,16
  run candela-new b2c1-512-$i $W5 $T --reference $RT $H $B2 --spp 2,4,8,16
done
run candela-new b2c2-512 $W5 $T --reference $RT $H --coverage-block 2 --spp 2,4,8,16
run candela-new b3c1-512 $W5 $T --reference $RT $H --coverage-passes 1 --coverage-block 3 --spp 2,4,8,16
run candela-new b2c1-512-bias $W5 $T --reference $RT $H $B2 --spp 256
run candela-new pt1024 $W10 $T --reference $RT2 --mode pt --spp 32,48,64,128
run candela-new hy1024 $W10 $T --reference $RT2 $H --spp 2,4,8
run candela-new b2c1-1024 $W10 $T --reference $RT2 $H $B2 --spp 2,4,8
run candela-new hyconf $W5 $C --reference $RC $H --spp 64,128,256
run candela-new b2c1-conf $W5 $C --reference $RC $H $B2 --spp 64,128,256
timeout 60 ./profile_cache --scenes scenes --scene cornell-teapot --runs 3 --width 512 --height 384 --spp 4 --calls --host-trace $OUT/ht-def.csv > $OUT/pc-def.txt 2>&1; grep -E "cache phase|steps:|render " $OUT/pc-def.txt
timeout 60 ./profile_cache --scenes scenes --scene cornell-teapot --runs 3 --width 512 --height 384 --spp 2 --gather-rounds 1 --coverage-passes 0 --cache-scale 2 --calls --host-trace $OUT/ht-cheap.csv > $OUT/pc-cheap.txt 2>&1; grep -E "cache phase|steps:|render " $OUT/pc-cheap.txt
nvidia-smi --query-gpu=clocks.sm --format=csv,noheader
rm -f $OUT/w* $OUT/*.exr $OUT/*.png
cd $OUT && tar czf /tmp/all.tgz *.log *.csv *.txt && mv /tmp/all.tgz $OUT/all.tgz && rm -f *.log *.csv *.txt
