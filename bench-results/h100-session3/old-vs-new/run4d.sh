#!/bin/bash
set -u
for f in .gl/*.deb; do dpkg -x $f / >/dev/null 2>&1; done; ldconfig
cd .gpu
nvidia-smi --query-gpu=name --format=csv,noheader
T=scenes/cornell-teapot/cornell-teapot.obj; C=scenes/conference/conference.obj
R="./candela_old render --backend wgpu --width 1024 --height 768 --error 0.0001 -q"
one() { s=$1; d=$2; spp=$3; tag=$4; timeout 120 $R $s --max-depth $d --min-spp $spp --max-spp $spp -o $OUT/x.exr --stats $OUT/$tag.json > /dev/null 2>&1; rs=$(grep '"render_s"' $OUT/$tag.json | tr -dc '0-9.'); ps=$(grep '"passes"' $OUT/$tag.json | tr -dc '0-9'); echo "$tag render_s $rs passes $ps -> $(awk -v s=$spp -v t=$rs 'BEGIN{printf "%.1f", s*1024*768/t/1e6}') M samples/s"
}
for t in 1 2; do one $T 8 1024 old-teapot-d8-$t; done
one $T 32 1024 old-teapot-d32
one $C 8 256 old-conf-d8
true
rm -f $OUT/x.exr
R="./candela render --backend wgpu --width 1024 --height 768 --error 0.0001 -q"; one $T 8 1024 new-teapot-d8; one $C 8 256 new-conf-d8
