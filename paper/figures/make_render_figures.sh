#!/bin/sh
# Regenerates paper/figures/head_phantom_bone_render.png and cranium_bone_render.png: the bone
# surface of `vseg run` (max-flow on tets, after the surface filters) beside the marching cubes
# + Taubin + QEM baseline of the same run, one camera for both, drawn by `vseg render`; first
# on the built-in CT head phantom (oblique view from anterior, left and above), then on the
# real CT data/Cranium.inv3 (from anterior).
# Usage: paper/figures/make_render_figures.sh [BUILD_DIR]   (from the repository root)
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
# paper/figures/cranium_bone_render.png: the same two surfaces of `vseg run` on the real CT
# (data/Cranium.inv3), seen from anterior.
$V run data/Cranium.inv3 -o $T/cranium --quiet --no-volumes
$V render $T/cranium/bone.stl $T/cranium/bone_mc.stl -o $F/cranium_bone_render.png --side-by-side \
  --size 460x400 --view anterior --color bone --color bone \
  --title "VSeg bone (max-flow on tets)" --title "MC + Taubin + QEM baseline"
