#!/usr/bin/env bash
# The real viewer under Xvfb, driven with xdotool as a user would: try to open a broken scene file (the
# scene on screen must stay, with the error in the status line), select the short box of cornell-box, make
# it metal, undo with Ctrl+Z. The viewer then renders to N samples per pixel and writes its image, which must
# equal, bit for bit, `glint render` of the unedited scene. The viewer runs in an empty working folder with
# its own XDG_CONFIG_HOME: afterwards the working folder must still be empty (settings go to the
# configuration folder, images only where named).
set -euo pipefail
glint=$(realpath "$1")
out=$2/viewer-undo
spp=${3:-48}  # samples per pixel of both images (fewer in a sanitizer build, where each is 16 to 33 times slower)
rm -rf "$out"
mkdir -p "$out/cwd" "$out/config"
printf '{"camera": {"look_from": [0,0,5], "look_at": [0,0,0]}, "objects": [{"type": "sphere", "radius": -1' > "$out/broken.json"
export XDG_CONFIG_HOME="$out/config"
"$(dirname "$0")/with_xvfb.sh" 1024x768x24 bash -s "$glint" "$out" "$spp" "$(dirname "$0")" <<'INNER'
set -euo pipefail
glint=$(realpath "$1") out=$2 spp=$3
source "$4/drive_viewer.sh"
cd "$out/cwd"
# 600x500 and a scripted run, so the panel starts hidden; one thread, so that the edits come well before N spp.
viewer_start "$out/viewer.log" "$glint" --scene cornell-box --size 600x500 --threads 1 --exit-after-spp "$spp" \
  --screenshot "$out/viewer.pfm"
click 357 378                       # the short box, in the picture
await 'status: selected object' "the short box selected"
key F2                              # show the panel
await 'panel shown' "the panel shown"
click 58 82                         # the path field
key ctrl+a                          # its text selected
type_text "$out/broken.json"
key Return                          # open: fails, the scene stays
await 'status: error: .*broken.json' "the broken file refused"
click 50 369                        # the material's type
await 'popup shown' "the list of material types open"
click 30 410                        # metal
await 'edit step: material [0-9]+ metal' "the short box's material made metal"
key ctrl+z                          # undone: lambertian again
await 'status: undone' "the edit undone"
wait "$pid"
INNER
cat "$out/viewer.log"
grep -q "broken.json:1:.*invalid JSON" "$out/viewer.log"
grep -q "^glint: wrote $out/viewer.pfm at $spp spp" "$out/viewer.log"
[ -z "$(ls -A "$out/cwd")" ] || { echo "the viewer wrote into its working folder:"; ls -A "$out/cwd"; exit 1; }
[ -f "$out/config/glint/imgui.ini" ] || { echo "no imgui.ini in the configuration folder"; exit 1; }
"$glint" render --scene cornell-box --width 600 --height 500 --spp "$spp" --threads 2 --out "$out/render.pfm"
cmp "$out/viewer.pfm" "$out/render.pfm"
echo "after the edit and its undo the viewer renders the unedited scene, bit for bit"
