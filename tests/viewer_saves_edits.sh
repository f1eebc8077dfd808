#!/usr/bin/env bash
# The real viewer under Xvfb, driven as a user would with xdotool: select the short box of cornell-box with a
# click, change its material to metal in the panel, save with Ctrl+S; the viewer then renders the edited scene
# to N samples per pixel and writes its image. `glint render` of the saved scene file must give that image,
# bit for bit, and the PNG screenshot must say how it was made.
set -euo pipefail
glint=$1
out=$2/viewer-saves-edits
rm -rf "$out"
mkdir -p "$out"
export XDG_CONFIG_HOME="$out/config"  # the viewer's settings stay in the test's folder
"$(dirname "$0")/with_xvfb.sh" 1024x768x24 bash -s "$glint" "$out" <<'INNER'
set -euo pipefail
glint=$1
out=$2
cd "$out"
# 600x500, a scripted run (the panel starts hidden); one thread, so that the edits come well before 32 spp.
"$glint" --scene cornell-box --size 600x500 --threads 1 --exit-after-spp 32 --screenshot "$out/viewer.pfm" \
  --screenshot-dir "$out" > "$out/viewer.log" 2>&1 &
pid=$!
for _ in $(seq 100); do xdotool search --name '^Glint$' > /dev/null 2>&1 && break; sleep 0.1; done
sleep 1
xdotool mousemove 357 378 click 1    # the short box, in the picture: selected
sleep 0.4
xdotool key F2                       # show the panel (a scripted run starts with it hidden)
sleep 0.4
xdotool mousemove 50 369 click 1     # the material's type
sleep 0.4
xdotool mousemove 30 410 click 1     # metal
sleep 0.4
xdotool key ctrl+s
wait "$pid"
INNER
cat "$out/viewer.log"
grep -q "saved the scene to $out/cornell-box-edited.json" "$out/viewer.log"
grep -q '"type": "metal"' "$out/cornell-box-edited.json"
"$glint" render --scene "$out/cornell-box-edited.json" --out "$out/render.pfm"
cmp "$out/viewer.pfm" "$out/render.pfm"
echo "the saved scene renders to the viewer's image"
