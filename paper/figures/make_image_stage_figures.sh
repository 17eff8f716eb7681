#!/bin/sh
# Regenerates paper/figures/cranium_stage*.png: one axial slice (z = 30) of the Cranium CT
# (data/Cranium.inv3, 256x256x108, 0.957x0.957x1.5 mm) after each image stage, with the
# vseg CLI only.  Usage: paper/figures/make_image_stage_figures.sh [BUILD_DIR]
set -e
B=${1:-build}
V=$B/bin/vseg
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
F=paper/figures
Z=30
S="--axis z --index $Z --scale 2"
CT=data/Cranium.inv3
$V slice $CT $S --window -200:1500 -o $F/cranium_stage0_ct.png
$V filter diffuse $CT -o $T/diff.mha --kappa 60 --iterations 5
$V slice $T/diff.mha $S --window -200:1500 -o $F/cranium_stage1_diffused.png
$V edges $T/diff.mha -o $T/edges.mha --tissue bone,soft
$V slice $T/diff.mha $S --window -200:1500 --overlay $T/edges.mha -o $F/cranium_stage2_edges.png
$V corners $T/diff.mha -o $T/corners.xyz --radius 3 --t 400
$V slice $T/diff.mha $S --window -200:1500 --overlay $T/edges.mha --points $T/corners.xyz --depth 3 \
  -o $F/cranium_stage3_corners.png
$V sizing $T/edges.mha --mask -o $T/h.mha --medial $T/medial.mha --raw $T/hraw.mha --distance $T/dist.mha \
  --K 0.8 --T_avg 50 --L_min 1.5
$V slice $T/dist.mha $S --color --window 0:40 -o $F/cranium_stage4_edge_distance.png
$V slice $T/dist.mha $S --color --window 0:40 --overlay $T/edges.mha --overlay $T/medial.mha \
  -o $F/cranium_stage5_medial_axis.png
$V slice $T/h.mha $S --color -o $F/cranium_stage6_sizing.png
