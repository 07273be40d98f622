#!/usr/bin/env bash
# The README's two commands, on a fresh Debian/Ubuntu machine with Python >= 3.11:
#   bash scripts/dev.sh run [SCENARIO]   set up, run SCENARIO over ROS (lockstep), recorded to a
#                                        bag, with metrics.json, report.md and figures
#   bash scripts/dev.sh test [PYTEST ARGS]   set up, run the test suite
# plus `bash scripts/dev.sh lock` to regenerate requirements.lock from requirements.txt.
# Everything is installed into .venv (override with ROBOTCTL_VENV) from the pinned lock file.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
VENV=${ROBOTCTL_VENV:-.venv}
PY=${PYTHON:-python3}

pip() {  # pip, minus the machine's warnings about absent local find-links folders
  "$1" -m pip "${@:2}" 2> >(grep -v "^WARNING: Location 'file:" >&2)
}

need_python() {
  "$PY" -c 'import sys; sys.exit(sys.version_info < (3, 11))' 2>/dev/null || {
    echo "dev.sh: needs CPython >= 3.11 as '$PY' (set PYTHON=...)" >&2; exit 1; }
}

make_venv() {
  if "$PY" -m venv "$1" 2>/dev/null; then return; fi
  rm -rf "$1"
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    echo "dev.sh: python3 -m venv failed; installing python3-venv with apt-get" >&2
    apt-get update -qq && apt-get install -y -qq python3-venv >/dev/null
    "$PY" -m venv "$1" && return
  fi
  echo "dev.sh: '$PY -m venv' failed; install your distribution's python3-venv package" >&2
  exit 1
}

setup() {
  need_python
  [ -x "$VENV/bin/python" ] || make_venv "$VENV"
  touch "$VENV/COLCON_IGNORE"  # the venv holds ROS package.xml files colcon must not crawl
  local stamp
  stamp="$VENV/.installed-$(cat requirements.lock setup.py | sha256sum | cut -c1-16)"
  if [ ! -f "$stamp" ]; then
    pip "$VENV/bin/python" install -q --disable-pip-version-check -r requirements.lock
    pip "$VENV/bin/python" install -q --disable-pip-version-check --no-deps \
      --no-build-isolation --use-pep517 -e .
    rm -f "$VENV"/.installed-* && touch "$stamp"
  fi
  export ROS_AUTOMATIC_DISCOVERY_RANGE=${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}
}

case "${1:-}" in
  run)
    setup
    scenario=${2:-config/scara_rbfnn_fsmc.yaml}
    exec "$VENV/bin/robotctl" run "$scenario" "${@:3}"
    ;;
  test)
    setup
    shift
    exec "$VENV/bin/python" -m pytest "$@"
    ;;
  lock)
    need_python
    tmp=$(mktemp -d)
    "$PY" -m venv "$tmp/venv"
    pip "$tmp/venv/bin/python" install -q --disable-pip-version-check --dry-run \
      --ignore-installed -r requirements.txt --report "$tmp/report.json"
    # index names from pip's resolution report (pip freeze would print the wheels' internal
    # distribution names, which for the ROS wheels are not the names the index serves)
    "$PY" - "$tmp/report.json" > requirements.lock <<'PYEOF'
import json, sys
items = json.load(open(sys.argv[1]))["install"]
print("# Full pinned closure of requirements.txt, resolved by pip for CPython 3.11 on Linux.")
print("# Regenerate: bash scripts/dev.sh lock")
print("\n".join(sorted(f"{i['metadata']['name']}=={i['metadata']['version']}" for i in items)))
PYEOF
    rm -rf "$tmp"
    ;;
  *)
    echo "usage: bash scripts/dev.sh run [SCENARIO [robotctl args]] | test [pytest args] | lock" >&2
    exit 2
    ;;
esac
