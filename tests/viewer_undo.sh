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
rm -rf "$out"
mkdir -p "$out/cwd" "$out/config"
printf '{"camera": {"look_from": [0,0,5], "look_at": [0,0,0]}, "objects": [{"type": "sphere", "radius": -1' > "$out/broken.json"
export XDG_CONFIG_HOME="$out/config"
"$(dirname "$0")/with_xvfb.sh" 1024x768x24 bash -s "$glint" "$out" <<'INNER'
set -euo pipefail
glint=$(realpath "$1")
out=$2
cd "$out/cwd"
# 600x500 and a scripted run, so the panel starts hidden; one thread, so that the edits come well before 48 spp.
"$glint" --scene cornell-box --size 600x500 --threads 1 --exit-after-spp 48 --screenshot "$out/viewer.pfm" \
  > "$out/viewer.log" 2>&1 &
pid=$!
for _ in $(seq 100); do xdotool search --name '^Glint$' > /dev/null 2>&1 && break; sleep 0.1; done
sleep 1
xdotool mousemove 357 378 click 1    # the short box, in the picture: selected
sleep 0.4
xdotool key F2                       # show the panel
sleep 0.4
xdotool mousemove 58 82 click --repeat 3 1   # the path field: select its text
sleep 0.2
xdotool type "$out/broken.json"
xdotool mousemove 150 82 click 1     # Open JSON: fails, the scene stays
sleep 0.4
xdotool mousemove 50 369 click 1     # the material's type
sleep 0.4
xdotool mousemove 30 410 click 1     # metal
sleep 0.6
xdotool key ctrl+z                   # undone: lambertian again
wait "$pid"
INNER
cat "$out/viewer.log"
grep -q "broken.json:1:.*invalid JSON" "$out/viewer.log"
grep -q "^glint: wrote $out/viewer.pfm at 48 spp" "$out/viewer.log"
[ -z "$(ls -A "$out/cwd")" ] || { echo "the viewer wrote into its working folder:"; ls -A "$out/cwd"; exit 1; }
[ -f "$out/config/glint/imgui.ini" ] || { echo "no imgui.ini in the configuration folder"; exit 1; }
"$glint" render --scene cornell-box --width 600 --height 500 --spp 48 --threads 2 --out "$out/render.pfm"
cmp "$out/viewer.pfm" "$out/render.pfm"
echo "after the edit and its undo the viewer renders the unedited scene, bit for bit"
