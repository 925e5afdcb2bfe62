#!/bin/bash
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null 2>&1; done; ldconfig
cd .gpu
nvidia-smi --query-gpu=name --format=csv,noheader
T=scenes/cornell-teapot/cornell-teapot.obj; C=scenes/conference/conference.obj
RT=references/cornell-teapot/512x384/reference.exr; RC=references/conference/512x384/reference.exr
B="./candela bench --backend wgpu --width 512 --height 384 --time-limit 30"
timeout 25 $B $T --reference $RT --mode pt --spp 4,16,64,256,1024 -o $OUT/pt-teapot > $OUT/pt-teapot.log 2>&1
timeout 25 $B $T --reference $RT --mode hybrid --spp 1,4,16,64,256 -o $OUT/hy-teapot > $OUT/hy-teapot.log 2>&1
timeout 25 $B $T --reference $RT --mode hybrid --gather-error 0 --spp 1,4,16,64,256 -o $OUT/hy-teapot-off > $OUT/hy-teapot-off.log 2>&1
timeout 60 $B $C --reference $RC --mode pt --spp 16,64,256,1024,4096 -o $OUT/pt-conf > $OUT/pt-conf.log 2>&1
timeout 60 $B $C --reference $RC --mode hybrid --spp 1,4,16,64,256,1024 -o $OUT/hy-conf > $OUT/hy-conf.log 2>&1
timeout 60 $B $C --reference $RC --mode hybrid --gather-error 0.02 --spp 1,4,16,64,256,1024 -o $OUT/hy-conf-e02 > $OUT/hy-conf-e02.log 2>&1
timeout 60 $B $C --reference $RC --mode hybrid --gather-error 0 --spp 16,256,1024 -o $OUT/hy-conf-off > $OUT/hy-conf-off.log 2>&1
timeout 60 $B $C --reference $RC --mode hybrid --gather-error 0 --gather-strata 32x32 --spp 16,256,1024 -o $OUT/hy-conf-off1024 > $OUT/hy-conf-off1024.log 2>&1
R="./candela render $C --backend wgpu --width 512 --height 384 --error 0.0001"
timeout 60 $R --mode hybrid --min-spp 1024 --max-spp 1024 -o $OUT/hy-conf-1024.exr --stats $OUT/hy-conf-1024.json 2>&1 | grep cache
timeout 60 $R --mode pt --min-spp 8192 --max-spp 8192 -q -o $OUT/pt-conf-8192.exr --stats $OUT/pt-conf-8192.json > /dev/null 2>&1
timeout 25 ./candela render $T --backend wgpu --width 512 --height 384 --mode hybrid --min-spp 4 --max-spp 4 -o $OUT/t.exr 2>&1 | grep cache
rm -f $OUT/*.png $OUT/t.exr
for l in $OUT/*.log; do echo "== $l"; grep -E "^spp|spp ladder: time" $l | tail -7; done
for j in $OUT/*.json; do echo "== $j"; grep -E '"(time_s|cache_s|cache_points|spp_mean|cache_gather_s|cache_records_s|cache_coverage_s|cache_gather_rays)"' $j | tr -d '\n'; echo; done
