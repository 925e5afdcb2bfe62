#!/bin/bash
for f in .gl/*.deb; do dpkg -x $f / >/dev/null 2>&1; done; ldconfig
cd .gpu2; for g in bin/*.gz; do gunzip -f $g; done; chmod +x bin/*
T=scenes/cornell-teapot/cornell-teapot.obj
for c in d109249 f57d026 63951ac 74721fd 759277f 6c1fc6a; do
  for rep in 1 2; do
    /usr/bin/time -f "wall %e s" ./bin/candela-$c render $T --backend wgpu --mode hybrid --width 512 --height 384 --spp 16 -o $OUT/$c-$rep.png > $OUT/$c-$rep.log 2>&1
    echo "$c rep$rep: $(grep -oE 'cache: .*' $OUT/$c-$rep.log | tr '\r' '\n' | tail -1 | cut -c1-260) | $(tail -1 $OUT/$c-$rep.log)"
  done
done
rm -f $OUT/*.png
