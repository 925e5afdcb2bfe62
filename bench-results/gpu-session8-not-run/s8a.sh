#!/bin/bash
# Session 8, call A, at 42ce4f0 (e06d389 plus profile_cache --lookups): session 7's call A (never run), plus cheaper shadow sampling
# and pass profiles of the default hybrid and of pt. Time to error after the first pass
# fills the budget (5821cca) and the fused hybrid bounce (0dcdbe4), cornell-teapot at 512x384 and
# 1024x768, conference; where a pass's time goes (profile_cache --calls).
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null 2>&1; done; ldconfig
cd .gpu
nvidia-smi --query-gpu=name --format=csv,noheader
T=scenes/cornell-teapot/cornell-teapot.obj; C=scenes/conference/conference.obj
RT=references/cornell-teapot/512x384/reference.exr; RC=references/conference/512x384/reference.exr
RT2=references/cornell-teapot/1024x768/reference.exr
B="./candela bench --backend wgpu --width 512 --height 384 --time-limit 30"
B2="./candela bench --backend wgpu --width 1024 --height 768 --time-limit 30"
run() { n=$1; shift; timeout 40 $B "$@" -o $OUT/$n > $OUT/$n.log 2>&1; echo "== $n"; grep -E "^spp|cache" $OUT/$n.log | tail -9; }
run2() { n=$1; shift; timeout 40 $B2 "$@" -o $OUT/$n > $OUT/$n.log 2>&1; echo "== $n"; grep -E "^spp|cache" $OUT/$n.log | tail -9; }
run hy-teapot-cheap $T --reference $RT --mode hybrid --spp 2,4,6,8,16,64 --gather-rounds 1 --coverage-passes 0
run hy-teapot $T --reference $RT --mode hybrid --spp 2,4,8,16,64
run hy-teapot-cheap-sr2 $T --reference $RT --mode hybrid --spp 2,4,6,8,16,64 --gather-rounds 1 --coverage-passes 0 --shadow-rays 2
run hy-teapot-cheap-sr1 $T --reference $RT --mode hybrid --spp 2,4,6,8,16,64 --gather-rounds 1 --coverage-passes 0 --shadow-rays 1
run pt-teapot $T --reference $RT --mode pt --spp 32,48,64,128
run2 hy-teapot-1024 $T --reference $RT2 --mode hybrid --spp 1,2,4,8,16
run2 hy-teapot-1024-cheap $T --reference $RT2 --mode hybrid --spp 1,2,4,8,16 --gather-rounds 1 --coverage-passes 0
run2 pt-teapot-1024 $T --reference $RT2 --mode pt --spp 32,48,64,128
P="./profile_cache --scenes scenes --scene cornell-teapot --calls --runs 1"
i=0
for v in "--spp 8 --gather-rounds 1 --coverage-passes 0" "--spp 8 --gather-rounds 1 --coverage-passes 0 --separate" "--spp 8 --lookups" "--pt --spp 64"; do
  i=$((i+1)); echo "== pc $v"; timeout 60 $P $v > $OUT/pc-$i.txt 2> $OUT/pc-$i.log; grep -E "cache phase [0-9]|steps|render |pass calls|GPU time|lookup" $OUT/pc-$i.txt
done
echo "== pc conference --lookups"; timeout 60 ./profile_cache --scenes scenes --scene conference --runs 1 --lookups > $OUT/pc-conf.txt 2> $OUT/pc-conf.log; grep -E "cache phase [0-9]|lookup" $OUT/pc-conf.txt
run hy-conf $C --reference $RC --mode hybrid --spp 64,128,192,256
run pt-conf $C --reference $RC --mode pt --spp 1024,1536
rm -f $OUT/*.png $OUT/*.exr $OUT/*.csv
