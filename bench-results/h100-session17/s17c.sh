#!/bin/bash
# Session 17, call C (about five minutes): old (24ed614) against new binaries, interleaved, both
# with a second of GPU warm-up first; time to error of hybrid (defaults and the cheap cache) and
# pt on cornell-teapot 512x384 and 1024x768, then conference 512x384; host timeline of the
# default 1024 render.
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null 2>&1; done; ldconfig
cd .gpu
cat COMMIT; nvidia-smi --query-gpu=name,clocks.sm --format=csv,noheader
T=scenes/cornell-teapot/cornell-teapot.obj; C=scenes/conference/conference.obj
RT=references/cornell-teapot/512x384/reference.exr; RT2=references/cornell-teapot/1024x768/reference.exr
RC=references/conference/512x384/reference.exr
CH="--gather-rounds 1 --coverage-passes 0"
warm() { timeout 20 ./candela bench --backend wgpu --width 512 --height 384 $T --reference $RT --mode pt --spp 64 -o $OUT/w > /dev/null 2>&1; }
run() { n=$1; b=$2; shift 2; timeout 60 ./$b bench --backend wgpu --time-limit 20 "$@" -o $OUT/$n > $OUT/$n.log 2>&1; echo "== $n ($b)"; grep -E "^spp|time to" $OUT/$n.log | sed -E 's/\(estimated [^)]*\)//' | tail -8; }
warm
for b in candela-old candela; do
  run hy512-$b $b --width 512 --height 384 $T --reference $RT --mode hybrid --spp 2,4,8,16
  run pt512-$b $b --width 512 --height 384 $T --reference $RT --mode pt --spp 32,48,64,128
  run ch512-$b $b --width 512 --height 384 $T --reference $RT --mode hybrid --spp 2,4,6,8 $CH
  run hy1024-$b $b --width 1024 --height 768 $T --reference $RT2 --mode hybrid --spp 2,4,8
  run pt1024-$b $b --width 1024 --height 768 $T --reference $RT2 --mode pt --spp 32,48,64,128
  run ch1024-$b $b --width 1024 --height 768 $T --reference $RT2 --mode hybrid --spp 2,4,8 $CH
done
run hyconf-candela candela --width 512 --height 384 $C --reference $RC --mode hybrid --spp 64,128,256
run ptconf-candela candela --width 512 --height 384 $C --reference $RC --mode pt --spp 512,1024
P="./profile_cache --scenes scenes --scene cornell-teapot --runs 3 --width 1024 --height 768 --spp 4"
timeout 60 $P --calls --host-trace $OUT/ht-default.csv > $OUT/pc-default.txt 2>&1
echo "== pc default 1024"; grep -E "cache phase [0-9]|steps|render |from" $OUT/pc-default.txt
rm -f $OUT/*.png $OUT/*.exr $OUT/w*
