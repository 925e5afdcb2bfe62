#!/bin/bash
# Session 10, call A: the host timeline of the cheap cache phase, the bounce loop as one
# megakernel (--tail-lanes 4294967295) against the default, in profile_cache and in time to
# error (cornell-teapot 512x384 and 1024x768, hybrid and pt), then session 9's call A.
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null 2>&1; done; ldconfig
cd .gpu
nvidia-smi --query-gpu=name --format=csv,noheader
T=scenes/cornell-teapot/cornell-teapot.obj; C=scenes/conference/conference.obj
RT=references/cornell-teapot/512x384/reference.exr; RC=references/conference/512x384/reference.exr
RT2=references/cornell-teapot/1024x768/reference.exr
B="./candela bench --backend wgpu --width 512 --height 384 --time-limit 20"
B2="./candela bench --backend wgpu --width 1024 --height 768 --time-limit 20"
run() { n=$1; shift; timeout 30 $B "$@" -o $OUT/$n > $OUT/$n.log 2>&1; echo "== $n"; grep -E "^spp|cache" $OUT/$n.log | tail -8; }
run2() { n=$1; shift; timeout 30 $B2 "$@" -o $OUT/$n > $OUT/$n.log 2>&1; echo "== $n"; grep -E "^spp|cache" $OUT/$n.log | tail -8; }
MK="--tail-lanes 4294967295"; CHEAP="--gather-rounds 1 --coverage-passes 0"
P="./profile_cache --scenes scenes --scene cornell-teapot --runs 3"
echo "== host trace cheap"; timeout 60 $P --spp 4 $CHEAP --host-trace $OUT/ht-cheap.csv > $OUT/ht-cheap.txt 2>&1; grep -vE "^    (Gather|Trace|GBuffer|Upload)" $OUT/ht-cheap.txt | tail -42
echo "== host trace cheap megakernel"; timeout 60 $P --spp 4 $CHEAP $MK --host-trace $OUT/ht-cheap-mk.csv > $OUT/ht-cheap-mk.txt 2>&1; grep -E "cache phase [0-9]|render |span|from|steps" $OUT/ht-cheap-mk.txt
echo "== host trace pt"; timeout 60 $P --pt --spp 64 --host-trace $OUT/ht-pt.csv > $OUT/ht-pt.txt 2>&1; grep -A14 "host timeline" $OUT/ht-pt.txt
echo "== host trace pt megakernel"; timeout 60 $P --pt --spp 64 $MK --host-trace $OUT/ht-pt-mk.csv > $OUT/ht-pt-mk.txt 2>&1; grep -E "render |span|from" $OUT/ht-pt-mk.txt
run pt-teapot $T --reference $RT --mode pt --spp 32,48,64,128
run pt-teapot-mk $T --reference $RT --mode pt --spp 32,48,64,128 $MK
run hy-teapot-cheap $T --reference $RT --mode hybrid --spp 2,4,6,8,16 $CHEAP
run hy-teapot-cheap-mk $T --reference $RT --mode hybrid --spp 2,4,6,8,16 $CHEAP $MK
run hy-teapot $T --reference $RT --mode hybrid --spp 2,4,8,16
run hy-teapot-mk $T --reference $RT --mode hybrid --spp 2,4,8,16 $MK
run2 pt-teapot-1024 $T --reference $RT2 --mode pt --spp 32,48,64,128
run2 pt-teapot-1024-mk $T --reference $RT2 --mode pt --spp 32,48,64,128 $MK
run2 hy-teapot-1024 $T --reference $RT2 --mode hybrid --spp 1,2,4,8
run2 hy-teapot-1024-cheap $T --reference $RT2 --mode hybrid --spp 1,2,4,8 $CHEAP
run2 hy-teapot-1024-cheap-mk $T --reference $RT2 --mode hybrid --spp 1,2,4,8 $CHEAP $MK
for v in "--bounce-chunk 1" "--bounce-chunk 2" "--tail-lanes 262144" "--tail-lanes 0"; do
  n=$(echo "$v" | tr -d ' -'); echo "== pc cheap $v"; timeout 60 $P --spp 4 $CHEAP $v --host-trace $OUT/ht-$n.csv > $OUT/pc-$n.txt 2>&1; grep -E "cache phase [0-9]|render |span|from" $OUT/pc-$n.txt
done
P="./profile_cache --scenes scenes --scene cornell-teapot --calls --runs 1"
i=0
for v in "--spp 8 $CHEAP --lookups" "--spp 8 $CHEAP --separate" "--pt --spp 64" "--spp 8 $CHEAP $MK"; do
  i=$((i+1)); echo "== pc $v"; timeout 60 $P $v > $OUT/pc-$i.txt 2> $OUT/pc-$i.log; grep -E "cache phase [0-9]|steps|render |pass calls|GPU time|lookup" $OUT/pc-$i.txt
done
run hy-conf $C --reference $RC --mode hybrid --spp 64,128,192,256
run hy-conf-mk $C --reference $RC --mode hybrid --spp 64,128,192,256 $MK
run pt-conf $C --reference $RC --mode pt --spp 1024,1536
rm -f $OUT/*.png $OUT/*.exr
