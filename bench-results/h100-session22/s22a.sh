#!/bin/bash
# Session 22, call A (878bd1f's binaries, the defaults of 75a82ff): where the new defaults' cache phase
# spends its time at cornell-teapot 512x384 (profile_cache with the host timeline), and what the
# balanced refinement's hold at 2 spp costs the short bench rungs: the default ladder against
# --gather-rounds 1 (no refinement, so no hold; the same cache and the same samples wherever the
# refinement decides x1.00, as it does on every rung up to 16 spp here), each twice, pt beside them.
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null 2>&1; done; ldconfig
cd .gpu
cat COMMIT
T=scenes/cornell-teapot/cornell-teapot.obj; RT=references/cornell-teapot/512x384/reference.exr
RT2=references/cornell-teapot/1024x768/reference.exr
W5="--width 512 --height 384"; W10="--width 1024 --height 768"
timeout 20 ./candela bench --backend wgpu $W5 $T --reference $RT --mode pt --spp 64,64,64 -o $OUT/w > /dev/null 2>&1
nvidia-smi --query-gpu=name,clocks.sm --format=csv,noheader
run() { n=$1; shift 1; timeout 90 ./candela bench --backend wgpu --time-limit 30 "$@" -o $OUT/$n > $OUT/$n.log 2>&1; echo "== $n $*" | sed -E 's/scenes\/[^ ]*|references\/[^ ]*//g'; grep -E "^spp|time to" $OUT/$n.log | sed -E 's/\(estimated [^)]*\)//' | tail -6; }
timeout 60 ./profile_cache --scenes scenes --scene cornell-teapot --runs 3 $W5 --spp 4 --calls --host-trace $OUT/ht-def.csv > $OUT/pc-def.txt 2>&1; grep -E "cache phase|steps:|render |ms from" $OUT/pc-def.txt
# The same profile from a build of 878bd1f with timers (DBG lines) around the cache phase's host steps (diagnostic only).
timeout 60 ./profile_cache_dbg --scenes scenes --scene cornell-teapot --runs 3 $W5 --spp 4 > $OUT/pc-dbg.txt 2>&1; grep -E "DBG" $OUT/pc-dbg.txt | tail -10
run pt512 $W5 $T --reference $RT --mode pt --spp 32,48,64,128
for i in 1 2; do
  run hy512-$i $W5 $T --reference $RT --spp 2,4,8,16
  run r1-512-$i $W5 $T --reference $RT --spp 2,4,8,16 --gather-rounds 1
done
run hy1024 $W10 $T --reference $RT2 --spp 2,4,8
run r1-1024 $W10 $T --reference $RT2 --spp 2,4,8 --gather-rounds 1
nvidia-smi --query-gpu=clocks.sm --format=csv,noheader
rm -f $OUT/w* $OUT/*.exr $OUT/*.png
cd $OUT && tar czf /tmp/all.tgz *.log *.csv *.txt && mv /tmp/all.tgz $OUT/all.tgz && rm -f *.log *.csv *.txt
