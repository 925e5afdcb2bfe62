#!/bin/bash
# Session 23, call A: (1) the host steps on a persistent rayon pool (candela, profile_cache of 64d66f3)
# against a thread spawned per fork (candela-old, profile_cache-old: f17cd2b); (2) --bounce-chunk 2
# against the default 4 for pt, the gathers and the hybrid passes; cornell-teapot 512x384 and 1024x768,
# conference 512x384, pt beside them for the ratios.
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null 2>&1; done; ldconfig
cd .gpu
cat COMMIT; nproc
gunzip -k scenes/conference/conference.obj.gz
T=scenes/cornell-teapot/cornell-teapot.obj; C=scenes/conference/conference.obj
RT=references/cornell-teapot/512x384/reference.exr; RT2=references/cornell-teapot/1024x768/reference.exr
RC=references/conference/512x384/reference.exr
W5="--width 512 --height 384"; W10="--width 1024 --height 768"
timeout 30 ./candela bench --backend wgpu $W5 $T --reference $RT --mode pt --spp 64,64,64,64,64,64 -o $OUT/w > /dev/null 2>&1
nvidia-smi --query-gpu=name,clocks.sm --format=csv,noheader
pc() { b=$1; n=$2; shift 2; timeout 60 ./$b --scenes scenes --scene cornell-teapot --runs 3 "$@" > $OUT/pc-$n.txt 2>&1; echo "== $b $n $*"; grep -E "cache phase [0-9]|steps:|render |GPU time of the passes" $OUT/pc-$n.txt | sed -E 's/ in [0-9]+ dispatches.*//'; }
for r in 1 2; do
  for b in profile_cache-old profile_cache; do
    pc $b $b-512-4-$r $W5 --spp 4
    pc $b $b-512-16-$r $W5 --spp 16
  done
done
pc profile_cache new-512-16-bc2 $W5 --spp 16 --bounce-chunk 2
pc profile_cache new-512-2-g1 $W5 --spp 2 --gather-rounds 1
pc profile_cache new-512-2-g1-bc2 $W5 --spp 2 --gather-rounds 1 --bounce-chunk 2
pc profile_cache-old old-1024-8 $W10 --spp 8
pc profile_cache new-1024-8 $W10 --spp 8
run() { b=$1; n=$2; shift 2; timeout 120 ./$b bench --backend wgpu --time-limit 30 "$@" -o $OUT/$n > $OUT/$n.log 2>&1; echo "== $b $n $*" | sed -E 's/scenes\/[^ ]*|references\/[^ ]*//g'; grep -E "^spp|time to" $OUT/$n.log | sed -E 's/\(estimated [^)]*\)//' | tail -6; }
BC="--bounce-chunk 2"
run candela pt512 $W5 $T --reference $RT --mode pt --spp 32,48,64,128
run candela pt512-bc2 $W5 $T --reference $RT --mode pt --spp 32,48,64,128 $BC
for i in 1 2; do
  run candela-old old512-$i $W5 $T --reference $RT --spp 2,4,8,16
  run candela new512-$i $W5 $T --reference $RT --spp 2,4,8,16
  run candela new512-bc2-$i $W5 $T --reference $RT --spp 2,4,8,16 $BC
done
run candela pt1024 $W10 $T --reference $RT2 --mode pt --spp 32,48,64,128
run candela pt1024-bc2 $W10 $T --reference $RT2 --mode pt --spp 32,48,64,128 $BC
run candela-old old1024 $W10 $T --reference $RT2 --spp 2,4,8
run candela new1024 $W10 $T --reference $RT2 --spp 2,4,8
run candela new1024-bc2 $W10 $T --reference $RT2 --spp 2,4,8 $BC
run candela conf $C --reference $RC --spp 64,128,256
run candela conf-bc2 $C --reference $RC --spp 64,128,256 $BC
run candela ptconf $C --reference $RC --mode pt --spp 1024,1280
run candela ptconf-bc2 $C --reference $RC --mode pt --spp 1024,1280 $BC
nvidia-smi --query-gpu=clocks.sm --format=csv,noheader
rm -f $OUT/w* $OUT/*.exr $OUT/*.png
cd $OUT && tar czf /tmp/all.tgz *.log *.csv *.txt && mv /tmp/all.tgz $OUT/all.tgz && rm -f *.log *.csv *.txt
