#!/bin/bash
# Session 24, call F (the stand-ins made beside the gather too, `COMMIT`): five interleaved repeats of the cornell-teapot
# 512x384 ladders with the predicted coverage pass (default) and without (--coverage-probe off),
# with and without the balanced refinement (--gather-rounds 1), pt twice; host timelines of
# 4-spp renders both ways.
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null 2>&1; done; ldconfig
cd .gpu
cat COMMIT; nproc; lscpu | grep "Model name"
T=scenes/cornell-teapot/cornell-teapot.obj; RT=references/cornell-teapot/512x384/reference.exr
W5="--width 512 --height 384"
timeout 30 ./candela bench --backend wgpu $W5 $T --reference $RT --mode pt --spp 64,64,64,64,64,64 -o $OUT/w > /dev/null 2>&1
nvidia-smi --query-gpu=name,clocks.sm --format=csv,noheader
run() { n=$1; shift 1; timeout 120 ./candela bench --backend wgpu --time-limit 30 "$@" -o $OUT/$n > $OUT/$n.log 2>&1; echo "== $n $(grep -E '^spp [0-9]' $OUT/$n.log | awk '{print $6}' | tr '\n' ' ')"; }
run pt512-1 $W5 $T --reference $RT --mode pt --spp 32,48,64,128
for i in 1 2 3 4 5; do
  run on512-$i $W5 $T --reference $RT --spp 2,4,8,16
  run off512-$i $W5 $T --reference $RT --spp 2,4,8,16 --coverage-probe off
  run on512g1-$i $W5 $T --reference $RT --spp 2,4,8,16 --gather-rounds 1
  run off512g1-$i $W5 $T --reference $RT --spp 2,4,8,16 --gather-rounds 1 --coverage-probe off
done
run pt512-2 $W5 $T --reference $RT --mode pt --spp 32,48,64,128
gunzip -kf scenes/conference/conference.obj.gz
C=scenes/conference/conference.obj; RC=references/conference/512x384/reference.exr
RT2=references/cornell-teapot/1024x768/reference.exr; W10="--width 1024 --height 768"
run on1024 $W10 $T --reference $RT2 --spp 2,4,8
run off1024 $W10 $T --reference $RT2 --spp 2,4,8 --coverage-probe off
run confon $W5 $C --reference $RC --spp 64,128,256
run confoff $W5 $C --reference $RC --spp 64,128,256 --coverage-probe off
./candela render --backend wgpu $W5 $C --min-spp 4 --max-spp 4 -o $OUT/r.exr 2>&1 | grep "cache:"
pc() { n=$1; shift 1; timeout 60 ./profile_cache --scenes scenes --scene cornell-teapot --runs 3 "$@" > $OUT/pc-$n.txt 2>&1; echo "== $n $*"; grep -E "cache phase [0-9]|clamped|steps:|hit probe|gather  |render |GPU time|from [0-9]" $OUT/pc-$n.txt | sed -E 's/ in [0-9]+ dispatches:/:/' | cut -c1-220; }
pc on-4 $W5 --spp 4 --host-trace $OUT/ht-on-4.txt
pc off-4 $W5 --spp 4 --coverage-probe 0 --host-trace $OUT/ht-off-4.txt
pc on-4b $W5 --spp 4 --host-trace $OUT/ht-on-4b.txt
nvidia-smi --query-gpu=clocks.sm --format=csv,noheader
rm -f $OUT/w* $OUT/*.exr $OUT/*.png
cd $OUT && tar czf /tmp/all.tgz *.log *.csv *.txt && mv /tmp/all.tgz $OUT/all.tgz && rm -f *.log *.csv *.txt
