#!/usr/bin/env bash
# Runs a command on a private Xvfb server: tests/with_xvfb.sh WxHxD COMMAND [ARGS...]
# Xvfb chooses a free display itself (-displayfd), so two runs at once, or a stale lock file left by a
# killed server, never make it pick a display that is taken (as `xvfb-run -a` can, between its check and
# the server's start). The server is stopped when the command ends; the command's status is returned.
set -euo pipefail
screen=$1
shift
dir=$(mktemp -d)
Xvfb -displayfd 3 -screen 0 "$screen" -nolisten tcp -noreset 3> "$dir/display" 2> "$dir/xvfb.log" &
server=$!
trap 'kill "$server" 2> /dev/null; wait "$server" 2> /dev/null; rm -rf "$dir"' EXIT
for _ in $(seq 100); do
  [ -s "$dir/display" ] && break
  kill -0 "$server" 2> /dev/null || { echo "with_xvfb: Xvfb did not start:"; cat "$dir/xvfb.log"; exit 1; }
  sleep 0.1
done
[ -s "$dir/display" ] || { echo "with_xvfb: Xvfb gave no display in 10 s"; cat "$dir/xvfb.log"; exit 1; }
export DISPLAY=":$(head -n1 "$dir/display")"
status=0
"$@" || status=$?
exit "$status"
