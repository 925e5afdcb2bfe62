#!/bin/bash
# Session 19, call C (the same warm H100 after call B): pt on conference, knobs at 512x384 (cache scale 2, coverage passes 0 and 1),
# 32-ray rounds at 1024x768, and the 1024x768 profile with host gaps.
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null 2>&1; done; ldconfig
cd .gpu
cat COMMIT
T=scenes/cornell-teapot/cornell-teapot.obj; C=scenes/conference/conference.obj
RT=references/cornell-teapot/512x384/reference.exr; RT2=references/cornell-teapot/1024x768/reference.exr
RC=references/conference/512x384/reference.exr
timeout 20 ./candela bench --backend wgpu --width 512 --height 384 $T --reference $RT --mode pt --spp 64,64,64 -o $OUT/w > /dev/null 2>&1
timeout 20 ./candela bench --backend wgpu --width 1024 --height 768 $T --reference $RT2 --mode hybrid --spp 2,4 -o $OUT/w > /dev/null 2>&1
nvidia-smi --query-gpu=name,clocks.sm --format=csv,noheader
run() { n=$1; shift 1; timeout 60 ./candela bench --backend wgpu --time-limit 20 "$@" -o $OUT/$n > $OUT/$n.log 2>&1; echo "== $n $*" | sed -E 's/scenes\/[^ ]*|references\/[^ ]*//g'; grep -E "^spp|time to" $OUT/$n.log | sed -E 's/\(estimated [^)]*\)//' | tail -8; }
H="--mode hybrid"
run hy512-cs2 --width 512 --height 384 $T --reference $RT $H --cache-scale 2 --spp 2,4,8,16
run hy512-cov0 --width 512 --height 384 $T --reference $RT $H --coverage-passes 0 --spp 2,4,8,16
run hy512-cov1 --width 512 --height 384 $T --reference $RT $H --coverage-passes 1 --spp 2,4,8,16
run hy1024-4x8 --width 1024 --height 768 $T --reference $RT2 $H --gather-strata 4x8 --gather-rounds 32 --spp 2,4,8
run ptconf --width 512 --height 384 $C --reference $RC --mode pt --spp 256,512,1024
for r in 1024x768; do
  w=${r%x*}; h=${r#*x}
  timeout 60 ./profile_cache --scenes scenes --scene cornell-teapot --runs 3 --width $w --height $h --spp 4 --calls --host-trace $OUT/ht-$w.csv > $OUT/pc-$w.txt 2>&1
  echo "== pc $r"; grep -E "cache phase [0-9]|steps|render |from|Gather |UncoveredTexels|ResolveFilm|GPU time " $OUT/pc-$w.txt
  awk -F, 'NR>1 { s=$4+0; h=$5+0; g=s-e; if (g>0.8) printf "gap %7.2f ms before %s %s at %.1f\n", g, $1, $2, s; e=s+h }' $OUT/ht-$w.csv
done
nvidia-smi --query-gpu=clocks.sm --format=csv,noheader
rm -f $OUT/w* $OUT/*.exr $OUT/*.png
cd $OUT && tar czf /tmp/all.tgz *.log *.txt *.csv && mv /tmp/all.tgz $OUT/all.tgz && rm -f *.log *.txt *.csv
