#!/bin/sh
# Regenerates paper/figures/head_phantom_bone_render.png: the bone surface of `vseg run` on the
# built-in CT head phantom (max-flow on tets, after the surface filters) beside the marching
# cubes + Taubin + QEM baseline of the same run, one camera (oblique view from anterior, left
# and above), drawn by `vseg render`. Usage: paper/figures/make_render_figures.sh [BUILD_DIR]
set -e
B=${1:-build}
V=$B/bin/vseg
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
F=paper/figures
$V run phantom:head -o $T/head --quiet --no-volumes
$V render $T/head/bone.stl $T/head/bone_mc.stl -o $F/head_phantom_bone_render.png --side-by-side \
  --size 460x400 --view iso --color bone --color bone \
  --title "VSeg bone (max-flow on tets)" --title "MC + Taubin + QEM baseline"
