#!/bin/bash
for f in .gl/*.deb; do dpkg -x $f / >/dev/null 2>&1; done; ldconfig
cd .gpu2; for g in bin/*.gz; do gunzip -f $g; done; chmod +x bin/*
T=scenes/cornell-teapot/cornell-teapot.obj
go() { name=$1; shift; env "$@" ./bin/$B render $T --backend wgpu --mode hybrid --width 512 --height 384 --min-spp 16 --max-spp 16 -o $OUT/a.png > $OUT/$name.log 2>&1; echo "$name: $(grep -oE 'cache: .*' $OUT/$name.log | tr '\r' '\n' | tail -1 | sed 's/.*RMS, //')"; }
for rep in 1 2; do
B=candela-d109249; go base-$rep X=1
B=candela-x; go head-$rep X=1
go nofuse1-$rep X_NOFUSE1=1
go nostaging-$rep X_NOSTAGING=1
go both-$rep X_NOFUSE1=1 X_NOSTAGING=1
done
rm -f $OUT/*.png
