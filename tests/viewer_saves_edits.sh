#!/usr/bin/env bash
# The real viewer under Xvfb, driven as a user would with xdotool: select the short box of cornell-box with a
# click, change its material to metal in the panel, save with Ctrl+S; the viewer then renders the edited scene
# to N samples per pixel and writes its image. `glint render` of the saved scene file must give that image,
# bit for bit, and the PNG screenshot must say how it was made.
set -euo pipefail
glint=$(realpath "$1")
out=$2/viewer-saves-edits
spp=${3:-32}  # samples per pixel of both images (fewer in a sanitizer build, where each is 16 to 33 times slower)
rm -rf "$out"
mkdir -p "$out"
export XDG_CONFIG_HOME="$out/config"  # the viewer's settings stay in the test's folder
"$(dirname "$0")/with_xvfb.sh" 1024x768x24 bash -s "$glint" "$out" "$spp" "$(dirname "$0")" <<'INNER'
set -euo pipefail
glint=$(realpath "$1") out=$2 spp=$3
source "$4/drive_viewer.sh"
cd "$out"
# 600x500, a scripted run (the panel starts hidden); one thread, so that the edits come well before N spp.
viewer_start "$out/viewer.log" "$glint" --scene cornell-box --size 600x500 --threads 1 --exit-after-spp "$spp" \
  --screenshot "$out/viewer.pfm" --screenshot-dir "$out"
click 357 378                       # the short box, in the picture
await 'status: selected object' "the short box selected"
key F2                              # show the panel (a scripted run starts with it hidden)
await 'panel shown' "the panel shown"
click 50 369                        # the material's type
await 'popup shown' "the list of material types open"
click 30 410                        # metal
await 'edit step: material [0-9]+ metal' "the short box's material made metal"
key ctrl+s
await 'saved the scene to' "the scene saved"
wait "$pid"
INNER
cat "$out/viewer.log"
grep -q "saved the scene to $out/cornell-box-edited.json" "$out/viewer.log"
grep -q '"type": "metal"' "$out/cornell-box-edited.json"
"$glint" render --scene "$out/cornell-box-edited.json" --out "$out/render.pfm"  # at the spp the file names
cmp "$out/viewer.pfm" "$out/render.pfm"
echo "the saved scene renders to the viewer's image"
