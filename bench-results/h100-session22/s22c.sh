#!/bin/bash
# Session 22, call C: the hybrid tail kernel with four threads a path (bounce_finish_hybrid_quad, which
# splits each vertex's light samples) against one (bounce_finish_hybrid). The images are the same bit
# for bit (tests/tests/wgpu_hybrid.rs), so only time is compared: profile_cache renders (median of 3)
# with --quad-tail 1/0 interleaved, then bench ladders of the old binary (878bd1f, `candela`) and the new
# (`candela-quad`) at cornell-teapot 512x384 and 1024x768, pt beside them.
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null 2>&1; done; ldconfig
cd .gpu
cat COMMIT
T=scenes/cornell-teapot/cornell-teapot.obj; RT=references/cornell-teapot/512x384/reference.exr
RT2=references/cornell-teapot/1024x768/reference.exr
W5="--width 512 --height 384"; W10="--width 1024 --height 768"
timeout 30 ./candela bench --backend wgpu $W5 $T --reference $RT --mode pt --spp 64,64,64,64,64,64 -o $OUT/w > /dev/null 2>&1
nvidia-smi --query-gpu=name,clocks.sm --format=csv,noheader
P="./profile_cache --scenes scenes --scene cornell-teapot --runs 3"
pc() { n=$1; shift 1; timeout 60 $P "$@" > $OUT/pc-$n.txt 2>&1; echo "== $n $*"; grep -E "render |GPU time of the passes" $OUT/pc-$n.txt; }
for r in 1 2; do
  for q in 1 0; do
    pc q$q-512-16-$r $W5 --spp 16 --quad-tail $q
    pc q$q-512-4-$r $W5 --spp 4 --quad-tail $q
  done
done
for q in 1 0; do
  pc q$q-512-16-bc2 $W5 --spp 16 --quad-tail $q --bounce-chunk 2
  pc q$q-1024-8 $W10 --spp 8 --quad-tail $q
done
run() { b=$1; n=$2; shift 2; timeout 90 ./$b bench --backend wgpu --time-limit 30 "$@" -o $OUT/$n > $OUT/$n.log 2>&1; echo "== $b $n $*" | sed -E 's/scenes\/[^ ]*|references\/[^ ]*//g'; grep -E "^spp|time to" $OUT/$n.log | sed -E 's/\(estimated [^)]*\)//' | tail -6; }
run candela pt512 $W5 $T --reference $RT --mode pt --spp 32,48,64,128
for i in 1 2; do
  run candela old512-$i $W5 $T --reference $RT --spp 2,4,8,16
  run candela-quad quad512-$i $W5 $T --reference $RT --spp 2,4,8,16
done
run candela old1024 $W10 $T --reference $RT2 --spp 2,4,8
run candela-quad quad1024 $W10 $T --reference $RT2 --spp 2,4,8
nvidia-smi --query-gpu=clocks.sm --format=csv,noheader
rm -f $OUT/w* $OUT/*.exr $OUT/*.png
cd $OUT && tar czf /tmp/all.tgz *.log *.csv *.txt && mv /tmp/all.tgz $OUT/all.tgz && rm -f *.log *.csv *.txt
