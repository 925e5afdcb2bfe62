#!/bin/bash
# Session 17, call D: the host timeline of the default hybrid render at 1024x768 at fac5022, GPU
# warmed first; gaps over 0.8 ms between the host's GPU events (host work) listed.
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null 2>&1; done; ldconfig
cd .gpu
T=scenes/cornell-teapot/cornell-teapot.obj; RT=references/cornell-teapot/512x384/reference.exr
timeout 20 ./candela bench --backend wgpu --width 512 --height 384 $T --reference $RT --mode pt --spp 64,64,64 -o $OUT/w > /dev/null 2>&1
nvidia-smi --query-gpu=name,clocks.sm --format=csv,noheader
P="./profile_cache --scenes scenes --scene cornell-teapot --runs 3 --width 1024 --height 768 --spp 4"
for n in default cheap; do
  x=""; [ $n = cheap ] && x="--gather-rounds 1 --coverage-passes 0"
  timeout 60 $P $x --calls --host-trace $OUT/ht-$n.csv > $OUT/pc-$n.txt 2>&1
  echo "== pc $n 1024"; grep -E "cache phase [0-9]|steps|render |from|Gather |Trace |GPU time " $OUT/pc-$n.txt
  awk -F, 'NR>1 { s=$4+0; h=$5+0; g=s-e; if (g>0.8) printf "gap %7.2f ms before %s %s at %.1f\n", g, $1, $2, s; e=s+h }' $OUT/ht-$n.csv
done
nvidia-smi --query-gpu=clocks.sm --format=csv,noheader
rm -f $OUT/w*
