#!/bin/bash
# Session 21, call C: what sets a hybrid pass's fixed ~5 ms on cornell-teapot 512x384 (its last live paths run
# ~0.5 ms a bounce, one thread each)? Shadow rays per vertex (1, 2, 4) and the depth cap (biased, diagnostic only)
# against the new defaults (--coverage-passes 1 --coverage-block 2, given explicitly to ed5a481's binary);
# the lookup's cost against a ray's (profile_cache --lookups); the cheap cache's timeline at --max-depth 3.
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null 2>&1; done; ldconfig
cd .gpu
cat COMMIT
T=scenes/cornell-teapot/cornell-teapot.obj
RT=references/cornell-teapot/512x384/reference.exr
W5="--width 512 --height 384"
timeout 20 ./candela-new bench --backend wgpu $W5 $T --reference $RT --mode pt --spp 64,64,64 -o $OUT/w > /dev/null 2>&1
nvidia-smi --query-gpu=name,clocks.sm --format=csv,noheader
run() { n=$1; shift 1; timeout 60 ./candela-new bench --backend wgpu --time-limit 20 "$@" -o $OUT/$n > $OUT/$n.log 2>&1; echo "== $n $*" | sed -E 's/scenes\/[^ ]*|references\/[^ ]*//g'; grep -E "^spp|time to" $OUT/$n.log | sed -E 's/\(estimated [^)]*\)//' | tail -8; }
H="--mode hybrid --coverage-passes 1 --coverage-block 2"
run pt512 $W5 $T --reference $RT --mode pt --spp 32,48,64,128
run hy512 $W5 $T --reference $RT $H --spp 2,4,8,16
for s in 1 2; do run hy512-sr$s $W5 $T --reference $RT $H --shadow-rays $s --spp 2,4,8,16; done
for d in 2 3 5 8; do run hy512-d$d $W5 $T --reference $RT $H --max-depth $d --spp 2,4,8,16; done
run pt512-d5 $W5 $T --reference $RT --mode pt --max-depth 5 --spp 32,48,64,128
for d in 2 3 5 32; do
  timeout 60 ./profile_cache --scenes scenes --scene cornell-teapot --runs 3 $W5 --spp 2 --gather-rounds 1 --coverage-passes 0 --cache-scale 2 --max-depth $d --calls --host-trace $OUT/ht-cheap-d$d.csv > $OUT/pc-cheap-d$d.txt 2>&1; echo "== profile cheap max-depth $d"; grep -E "cache phase|render |GPU time of the passes" $OUT/pc-cheap-d$d.txt
done
timeout 90 ./profile_cache --scenes scenes --scene cornell-teapot --runs 3 $W5 --lookups > $OUT/pc-lookups.txt 2>&1; grep -iE "lookup|probe|ray" $OUT/pc-lookups.txt | tail -12
nvidia-smi --query-gpu=clocks.sm --format=csv,noheader
rm -f $OUT/w* $OUT/*.exr $OUT/*.png
cd $OUT && tar czf /tmp/all.tgz *.log *.csv *.txt && mv /tmp/all.tgz $OUT/all.tgz && rm -f *.log *.csv *.txt
