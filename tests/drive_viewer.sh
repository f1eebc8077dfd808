# Sourced by the scripts that drive the real viewer under Xvfb with xdotool, as a person would, on any
# machine and build. The viewer runs as a scripted run (--exit-after-spp), which reports on stderr the
# input each frame saw and each step it took (trace_frame in app/viewer/viewer.cpp). Every action here is
# one pointer move, one button or one key pressed or released, and returns once the viewer's log shows the
# input state it leads to: no action is sent before the viewer has taken the one before it in a frame of
# its own. No sleeps: a sanitizer build on a loaded machine, with frames of half a second, takes the same
# steps as a release build, only slower. Then `await` waits for the effect (a selection, the panel, a
# list, an edit, a save) named by the viewer's trace.
#
#   viewer_start LOG COMMAND...   start the viewer in the background (its output to LOG), wait until ready
#   await PATTERN WHAT            wait for a line matching PATTERN (an ERE) logged since the last action began
#   click X Y | key CHORD | type_text TEXT
#
# A step that does not come within GLINT_STEP_TIMEOUT seconds (default 300) fails with the log.

step_timeout=${GLINT_STEP_TIMEOUT:-300}
pointer_x=-1 pointer_y=-1
buttons=()
keys=()

viewer_start() {
  log=$1
  shift
  : > "$log"
  "$@" > "$log" 2>&1 &
  pid=$!
  since=0
  await 'viewer: ready$' "the window ready for input"
}

await() {
  wait_line "$1" "$2" "$since"
  since=$found
}

# wait_line PATTERN WHAT FROM: waits for a line after line FROM of the log to match PATTERN (an extended
# regular expression); sets found to its line number.
wait_line() {
  local deadline=$((SECONDS + step_timeout))
  # awk reads the file itself: a pipe into a grep that stops at its first match could end the writer
  # with SIGPIPE, and under pipefail a match would read as a failure.
  until found=$(PATTERN=$1 awk -v from="$3" 'NR > from && $0 ~ ENVIRON["PATTERN"] { print NR; exit }' "$log") &&
    [[ -n $found ]]; do
    if ! kill -0 "$pid" 2> /dev/null; then
      echo "drive_viewer: the viewer ended while the script waited for: $2"
      cat "$log"
      exit 1
    fi
    if ((SECONDS >= deadline)); then
      echo "drive_viewer: no sign in $step_timeout s of: $2"
      cat "$log"
      exit 1
    fi
    sleep 0.02
  done
}

# Each action starts a new span of the log for await: its effect may show while it is still under way
# (the panel appears while F2 is held).
begin_action() { since=$(wc -l < "$log"); }

# The state the viewer's trace prints: "input: pointer X,Y buttons [..] keys [..]", lists ascending.
expected_input() {
  local b k
  b=$(printf '%s\n' "${buttons[@]}" | sed '/^$/d' | sort -n | paste -sd' ')
  k=$(printf '%s\n' "${keys[@]}" | sed '/^$/d' | sort -n | paste -sd' ')
  printf 'viewer: input: pointer %s,%s buttons \\[%s\\] keys \\[%s\\]$' "$pointer_x" "$pointer_y" "$b" "$k"
}

# send WHAT XDOTOOL-ARGS...: one input event, then the state it leads to.
send() {
  local what=$1
  shift
  local from
  from=$(wc -l < "$log")
  xdotool "$@"
  wait_line "$(expected_input)" "$what" "$from"
}

move() {
  [[ $1 == "$pointer_x" && $2 == "$pointer_y" ]] && return 0
  pointer_x=$1 pointer_y=$2
  send "the pointer at $1,$2" mousemove "$1" "$2"
}

# click X Y: ImGui's button 0 is the left one (xdotool's 1).
click() {
  begin_action
  move "$1" "$2"
  buttons=(0)
  send "the left button pressed at $1,$2" mousedown 1
  buttons=()
  send "the left button released at $1,$2" mouseup 1
}

# GLFW's code of an xdotool key name (the ones the tests use).
glfw_key() {
  case $1 in
    ctrl) echo 341 ;;
    shift) echo 340 ;;
    Return) echo 257 ;;
    Escape) echo 256 ;;
    F[1-9]) echo $((289 + ${1#F})) ;;
    F1[0-2]) echo $((289 + ${1#F})) ;;
    [a-z]) printf '%d\n' "'${1^^}" ;;
    *) echo "drive_viewer: no GLFW code known for key '$1'" >&2; exit 1 ;;
  esac
}

# key CHORD: "F2", "ctrl+s": each key pressed in turn, then released in the reverse order.
key() {
  local names i
  IFS=+ read -ra names <<< "$1"
  begin_action
  for ((i = 0; i < ${#names[@]}; ++i)); do
    keys+=("$(glfw_key "${names[i]}")")
    send "$1: ${names[i]} pressed" keydown "${names[i]}"
  done
  for ((i = ${#names[@]} - 1; i >= 0; --i)); do
    unset 'keys[-1]'
    send "$1: ${names[i]} released" keyup "${names[i]}"
  done
}

# type_text TEXT: characters reach ImGui through its own queue, which no frame drops. The keys' own presses
# and releases show in the trace, so the next action waits until the log has been quiet for a while
# (the last of them taken).
type_text() {
  begin_action
  xdotool type --delay 5 "$1"
  local lines=-1 now
  while now=$(wc -l < "$log") && ((now != lines)); do
    lines=$now
    sleep 0.5
  done
}
