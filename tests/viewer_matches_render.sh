#!/usr/bin/env bash
# The viewer under Xvfb (Mesa's software OpenGL), run to N samples per pixel, must save exactly the image
# that `glint render` computes for the same scene, size, seed and samples: both use the same core.
set -euo pipefail
glint=$1
out=$2
scene=$3
mkdir -p "$out"
export XDG_CONFIG_HOME="$out/config"  # the viewer's settings stay in the test's folder
rm -f "$out/viewer-$scene".* "$out/render-$scene".*
for ext in png pfm; do
  "$(dirname "$0")/with_xvfb.sh" 640x480x24 "$glint" --scene "$scene" --size 96x72 --seed 11 --threads 2 \
    --exit-after-spp 5 --screenshot "$out/viewer-$scene.$ext"
  "$glint" render --scene "$scene" --width 96 --height 72 --seed 11 --spp 5 --threads 1 --out "$out/render-$scene.$ext"
  cmp "$out/viewer-$scene.$ext" "$out/render-$scene.$ext"
done
echo "viewer and render agree for $scene (png and pfm)"
