#!/usr/bin/env bash
# The two parts of `make test-blender`, run inside a Debian root (root.sh run SUITE ...):
#
#   in_root.sh pytest [PYTEST_ARGS...]   the test suite inside Blender, in the background
#   in_root.sh gui ZIP OUT               ZIP installed as a user installs it, then the GUI session's
#                                        screenshots in OUT (and its log, OUT/blender.log)
#
# Each prints one line with its result, the Blender version and the time; the exit code is non-zero
# when it failed.
set -euo pipefail

HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
CHECKOUT=$(cd "$HERE/../.." && pwd)
# The X screen, and Blender's window filling it: tall enough for the Graph Editor's whole KeyRig tab.
WIDTH=1040
HEIGHT=1100

# "Blender 5.2.2 LTS", the first line of `blender --version`.
blender_version() {
  local lines
  lines=$(blender --version 2>/dev/null) || true
  lines=${lines%%$'\n'*}
  echo "${lines:-Blender (its --version printed nothing)}"
}

finish() {
  local part=$1 status=$2 start=$3
  local result=passed
  [ "$status" = 0 ] || result=FAILED
  echo "real-blender: $part $result in $((SECONDS - start)) s"
  exit "$status"
}

run_pytest() {
  local start=$SECONDS status=0
  cd "$CHECKOUT"
  # Blender reads its user folder once, at start; the suite installs KeyRig there.
  BLENDER_USER_RESOURCES=$(mktemp -d) timeout 1800 \
    blender -b --factory-startup --python-exit-code 1 --python "$HERE/run_pytest.py" -- "$@" || status=$?
  finish "pytest inside $BLENDER" "$status" "$start"
}

run_gui() {
  local zip=$1 out=$2 start=$SECONDS status=0
  rm -rf "$out"
  mkdir -p "$out"
  local log=$out/blender.log
  export BLENDER_USER_RESOURCES
  BLENDER_USER_RESOURCES=$(mktemp -d)
  # As a user installs a downloaded zip from the command line; -e enables it in the saved preferences.
  blender -b --factory-startup -c extension install-file -r user_default -e "$zip" >"$log" 2>&1 || status=$?
  if [ "$status" != 0 ] || ! grep -q 'STATUS Installed "keyrig"' "$log"; then
    cat "$log"
    echo "real-blender: installing $zip failed"
    finish "GUI session in $BLENDER" 1 "$start"
  fi
  timeout 600 xvfb-run --auto-servernum --server-args="-screen 0 ${WIDTH}x${HEIGHT}x24" \
    blender --window-geometry 0 0 "$WIDTH" "$HEIGHT" --python "$HERE/gui_session.py" -- "$out" \
    >>"$log" 2>&1 || status=$?
  grep '^keyrig-gui:' "$log" || true
  # Any traceback fails, and any warning or error naming KeyRig (its files, classes, operators and
  # settings all have "keyrig" in their names), from Python or from Blender's layout code.
  local problems
  problems=$(grep -n -e 'Traceback' -e '^keyrig-gui: FAILED' "$log";
             grep -n -i 'keyrig' "$log" | grep -v ':keyrig-gui: ' | grep -i -E 'warning|error|not found|unknown') || true
  if [ -n "$problems" ]; then
    echo "real-blender: Blender reported problems, see $log:"
    echo "$problems"
    status=1
  elif ! grep -q '^keyrig-gui: done' "$log"; then
    tail -n 30 "$log"
    echo "real-blender: the GUI session did not finish (exit code $status), see $log"
    status=1
  fi
  finish "GUI session in $BLENDER" "$status" "$start"
}

BLENDER=$(blender_version)
case "${1:-}" in
  pytest) shift; run_pytest "$@" ;;
  gui) shift; run_gui "$@" ;;
  *) echo "usage: $0 pytest [PYTEST_ARGS...] | gui ZIP OUT" >&2; exit 2 ;;
esac
