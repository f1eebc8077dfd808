#!/usr/bin/env bash
# A soak test of the real viewer under Xvfb: for SECONDS, random key taps, mouse moves, clicks, drags and
# wheel steps anywhere in the window (the panel included, so its widgets get random edits), and every so
# often a scene switch (Page Down / Up) or the panel hidden and shown (F2). Every 2 s it checks that the process is alive and that its UI
# thread ran (its CPU time moved: a hung loop would not), and samples the resident size. The warm-up taps
# every key of the random set once, shows the help, the split view and a screenshot, and opens every
# built-in scene once (so that the allocator's and Mesa's high-water marks are reached), then cover. The
# resident size is measured on cover (the median of five readings a second apart) after the warm-up, again
# halfway through the random actions that follow, and at the end, which must not exceed the higher of the
# two by more than 5%: a leak grows through the second half too, while a high-water mark that one random
# action reached once in the first half (a CI run saw +5.8% so, with 38 scene switches) does not. Prints
# duration, actions, crashes and resident sizes; exit 1 on any failure (with the viewer's memory map
# summary and log).
#   tests/soak_viewer.sh GLINT SECONDS [WORK_DIR]
set -euo pipefail
glint=$(realpath "$1")
seconds=$2
work=${3:-$(mktemp -d)}
mkdir -p "$work"
export XDG_CONFIG_HOME="$work/config"  # the viewer's settings stay in the test's folder
"$(dirname "$0")/with_xvfb.sh" 1280x900x24 bash -s "$glint" "$seconds" "$work" <<'INNER'
set -euo pipefail
glint=$1 seconds=$2 work=$3
cd "$work"  # screenshots and saved scenes land here
"$glint" --scene cover --size 960x600 --threads 2 > viewer.log 2>&1 &
pid=$!
for _ in $(seq 100); do xdotool search --name '^Glint$' > /dev/null 2>&1 && break; sleep 0.1; done
sleep 1
rss() { awk '/VmRSS/ {print $2}' "/proc/$pid/status"; }
ui_ticks() { awk '{print $14 + $15}' "/proc/$pid/task/$pid/stat"; }
alive() { kill -0 "$pid" 2> /dev/null; }
# A measurement starts from one state: a click on the picture (closing any open list), Escape, Shift+R (the render
# settings of the start), Home (cover, the first built-in scene), then B (an A/B reference kept each time,
# so that one image of that size is held at every measurement).
open_cover() { xdotool mousemove 700 300 click 1; sleep 0.2; xdotool key Escape shift+r; sleep 0.2; xdotool key Home; sleep 2.5; xdotool key b; sleep 1; }
# The median of five readings a second apart: one reading can catch a pass's or a screenshot's passing buffer.
# Each measurement also keeps the process's memory map (smaps.LABEL), for a failure to say which mapping grew.
measure() { cp "/proc/$pid/smaps" "smaps.$1"; for _ in 1 2 3 4 5; do rss; sleep 1; done | sort -n | sed -n 3p; }
# The mappings whose resident size grew most from smaps.$1 to smaps.$2 (kB, start address, file or [anon]).
# A mapping is known by where it starts: the heap and an anonymous mapping keep their start as they grow.
grown() {
  awk 'FNR == 1 {file++} /^[0-9a-f]+-[0-9a-f]+ / {m = substr($1, 1, index($1, "-") - 1) " " ($6 == "" ? "[anon]" : $6)}
       /^Rss:/ {rss[file, m] = $2; seen[m] = 1}
       END {for (m in seen) if (rss[2, m] - rss[1, m] != 0) print rss[2, m] - rss[1, m], "kB", m}' "smaps.$1" "smaps.$2" | sort -rn | head -8
}
warm_up() {
  for k in "${keys[@]}"; do xdotool key "$k"; sleep 0.3; done
  xdotool key F1; sleep 0.5; xdotool key F1 b c; sleep 1; xdotool key F12; sleep 1; xdotool key c F2; sleep 0.5; xdotool key F2
  for _ in $(seq 0 11); do xdotool key Next; sleep 1.5; done
}
keys=(w a s d q e r Tab F1 question Escape F12 Left Right Up Down space BackSpace Return 1 2 5 0 period minus x b c
      ctrl+z ctrl+shift+z ctrl+y Next Prior Home End shift+r)
# After a phase that blocks the loop (the warm-up, a measurement), the stall check starts again from the
# UI's CPU time now: else its next 2 s window would be the few milliseconds since the phase ended.
rearm() { ticks=$(ui_ticks); last_check=$(date +%s); }
warmup=$(( seconds / 10 > 5 ? seconds / 10 : 5 ))  # random actions first, then the warm-up (about 45 s)
start=$(date +%s)
actions=0 switches=0 last_check=$start last_report=$start ticks=$(ui_ticks) baseline=0 halfway=0 rss_start=$(rss) stalls=0
while :; do
  now=$(date +%s)
  (( now - start >= seconds )) && break
  alive || { echo "soak: the viewer died after $((now - start)) s, $actions actions"; tail -5 viewer.log; exit 1; }
  if (( baseline == 0 && now - start >= warmup )); then
    warm_up; open_cover; baseline=$(measure warm-up); baseline_at=$(( $(date +%s) - start ))
    echo "soak: after warm-up (${baseline_at} s: every key, the help, the split view, a screenshot and every scene once) resident ${baseline} kB on cover"
    rearm
  fi
  if (( baseline > 0 && halfway == 0 && now - start >= (baseline_at + seconds) / 2 )); then
    open_cover; halfway=$(measure halfway); echo "soak: halfway ($(( $(date +%s) - start )) s, $actions actions) resident ${halfway} kB on cover"
    rearm
  fi
  x=$((RANDOM % 960)) y=$((RANDOM % 600))
  case $((RANDOM % 10)) in
    0|1|2) xdotool key "${keys[RANDOM % ${#keys[@]}]}" ;;
    3) xdotool mousemove "$x" "$y" ;;
    4|5) xdotool mousemove "$x" "$y" click 1 ;;
    6) xdotool mousemove "$x" "$y" mousedown 1 mousemove $(( (x + RANDOM % 200) % 960 )) $(( (y + RANDOM % 200) % 600 )) mouseup 1 ;;
    7) xdotool mousemove "$x" "$y" mousedown 3 mousemove $(( (x + 50) % 960 )) $(( (y + 30) % 600 )) mouseup 3 ;;
    8) xdotool mousemove "$x" "$y" click --repeat $((1 + RANDOM % 3)) $((4 + RANDOM % 2)) ;;
    9) if (( RANDOM % 4 == 0 )); then xdotool key F2; sleep 0.3; xdotool key F2
       else xdotool key "$( (( RANDOM % 2 )) && echo Next || echo Prior)"; switches=$((switches + 1)); fi ;;
  esac
  actions=$((actions + 1))
  sleep 0.0$((RANDOM % 5))
  if (( now - last_check >= 2 )); then
    t=$(ui_ticks)
    if (( t == ticks )); then
      stalls=$((stalls + 1))
      echo "soak: the UI thread did not run for 2 s at $((now - start)) s (state $(awk '{print $3}' /proc/$pid/task/$pid/stat), waiting in $(cat /proc/$pid/task/$pid/wchan 2>/dev/null))"
    fi
    ticks=$t last_check=$now
  fi
  if (( now - last_report >= 60 )); then echo "soak: $((now - start)) s, $actions actions, resident $(rss) kB"; last_report=$now; fi
done
alive || { echo "soak: the viewer died at the end"; exit 1; }
open_cover
rss_end=$(measure end)
summary=$(grep -E '^(Rss|Anonymous|Pss_File)' "/proc/$pid/smaps_rollup" | tr -s ' ' | paste -sd ' ')
kill "$pid"; wait "$pid" 2> /dev/null || true
echo "soak: ${seconds} s, ${actions} actions (${switches} scene switches), 0 crashes, ${stalls} stalls; resident ${rss_start} kB at start, ${baseline} kB after warm-up, ${halfway} kB halfway, ${rss_end} kB at the end (cover each time)"
(( stalls == 0 )) || { echo "soak: the UI stalled"; exit 1; }
(( baseline > 0 && halfway > 0 )) || { echo "soak: too short for a warm-up and a halfway measurement"; exit 1; }
reference=$(( halfway > baseline ? halfway : baseline ))
reference_label=$( (( halfway > baseline )) && echo halfway || echo warm-up )
if (( rss_end * 100 > reference * 105 )); then
  echo "soak: resident size grew by more than 5% from ${reference} kB (at the end: $summary)"
  echo "soak: the mappings that grew most since the ${reference_label} measurement:"; grown "$reference_label" end || true
  tail -20 viewer.log; exit 1
fi
echo "soak: passed"
INNER
