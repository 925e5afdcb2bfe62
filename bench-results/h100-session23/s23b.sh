#!/bin/bash
# Session 23, call B: 11ccb5d (rayon ThreadJoin, bounce chunk 2 by default). Conference (which call A
# ran at the wrong size) with the new default against --bounce-chunk 4, pt beside it; cornell-teapot
# ladders of the new defaults with pt for the ratios; host timelines of the cache phase at 512x384.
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
run() { b=$1; n=$2; shift 2; timeout 120 ./$b bench --backend wgpu --time-limit 30 "$@" -o $OUT/$n > $OUT/$n.log 2>&1; echo "== $b $n $*" | sed -E 's/scenes\/[^ ]*|references\/[^ ]*//g'; grep -E "^spp|time to|error" $OUT/$n.log | sed -E 's/\(estimated [^)]*\)//' | tail -6; }
B4="--bounce-chunk 4"
run candela conf $W5 $C --reference $RC --spp 64,128,256
run candela conf-bc4 $W5 $C --reference $RC --spp 64,128,256 $B4
run candela ptconf $W5 $C --reference $RC --mode pt --spp 1024,1280
run candela ptconf-bc4 $W5 $C --reference $RC --mode pt --spp 1024,1280 $B4
run candela pt512 $W5 $T --reference $RT --mode pt --spp 32,48,64,128
for i in 1 2 3; do run candela hy512-$i $W5 $T --reference $RT --spp 2,4,8,16; done
run candela hy1024 $W10 $T --reference $RT2 --spp 2,4,8
run candela pt1024 $W10 $T --reference $RT2 --mode pt --spp 32,48,64,128
pc() { n=$1; shift 1; timeout 60 ./profile_cache --scenes scenes --scene cornell-teapot --runs 3 "$@" > $OUT/pc-$n.txt 2>&1; echo "== $n $*"; grep -E "cache phase [0-9]|steps:|render |GPU time|from [0-9]" $OUT/pc-$n.txt | sed -E 's/ in [0-9]+ dispatches:/:/' | cut -c1-200; }
pc 512-2 $W5 --spp 2 --host-trace $OUT/ht-512-2.txt
pc 512-16 $W5 --spp 16 --host-trace $OUT/ht-512-16.txt
pc 512-2-g1 $W5 --spp 2 --gather-rounds 1 --host-trace $OUT/ht-512-2-g1.txt
nvidia-smi --query-gpu=clocks.sm --format=csv,noheader
rm -f $OUT/w* $OUT/*.exr $OUT/*.png
cd $OUT && tar czf /tmp/all.tgz *.log *.csv *.txt && mv /tmp/all.tgz $OUT/all.tgz && rm -f *.log *.csv *.txt
