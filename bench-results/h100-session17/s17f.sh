#!/bin/bash
# Session 17, call F: the final binaries (4aab31f: the mask walk skips covered blocks) against 24ed614, GPU warmed first;
# time to error of hybrid (defaults) and pt on cornell-teapot 512 and 1024 and conference 512;
# the default 1024 render's host gaps; default/cheap/default profiles in a row (first gather).
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null 2>&1; done; ldconfig
cd .gpu
cat COMMIT
T=scenes/cornell-teapot/cornell-teapot.obj; C=scenes/conference/conference.obj
RT=references/cornell-teapot/512x384/reference.exr; RT2=references/cornell-teapot/1024x768/reference.exr
RC=references/conference/512x384/reference.exr
timeout 20 ./candela bench --backend wgpu --width 512 --height 384 $T --reference $RT --mode pt --spp 64,64,64 -o $OUT/w > /dev/null 2>&1
nvidia-smi --query-gpu=name,clocks.sm --format=csv,noheader
run() { n=$1; b=$2; shift 2; timeout 60 ./$b bench --backend wgpu --time-limit 20 "$@" -o $OUT/$n > $OUT/$n.log 2>&1; echo "== $n ($b)"; grep -E "^spp|time to" $OUT/$n.log | sed -E 's/\(estimated [^)]*\)//' | tail -8; }
for b in candela candela-old candela; do
  run hy512-$b $b --width 512 --height 384 $T --reference $RT --mode hybrid --spp 2,4,8,16
  run hy1024-$b $b --width 1024 --height 768 $T --reference $RT2 --mode hybrid --spp 2,4,8
done
run pt512 candela --width 512 --height 384 $T --reference $RT --mode pt --spp 32,48,64,128
run pt1024 candela --width 1024 --height 768 $T --reference $RT2 --mode pt --spp 32,48,64,128
run hyconf candela --width 512 --height 384 $C --reference $RC --mode hybrid --spp 64,128,256
P="./profile_cache --scenes scenes --scene cornell-teapot --runs 3 --width 1024 --height 768 --spp 4"
for n in default cheap default2; do
  x=""; [ $n = cheap ] && x="--gather-rounds 1 --coverage-passes 0"
  timeout 60 $P $x --calls --host-trace $OUT/ht-$n.csv > $OUT/pc-$n.txt 2>&1
  echo "== pc $n 1024"; grep -E "cache phase [0-9]|steps|render |from|Gather |UncoveredTexels|GPU time " $OUT/pc-$n.txt
  awk -F, 'NR>1 { s=$4+0; h=$5+0; g=s-e; if (g>0.8) printf "gap %7.2f ms before %s %s at %.1f\n", g, $1, $2, s; e=s+h }' $OUT/ht-$n.csv
done
nvidia-smi --query-gpu=clocks.sm --format=csv,noheader
rm -f $OUT/w* $OUT/*.exr $OUT/*.png
cd $OUT && tar czf /tmp/all.tgz *.log *.txt *.csv && mv /tmp/all.tgz $OUT/all.tgz && rm -f *.log *.txt *.csv
