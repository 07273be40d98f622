#!/usr/bin/env bash
# The README's two commands, on a fresh Debian/Ubuntu machine with Python >= 3.11:
#   bash scripts/dev.sh run [SCENARIO]   set up, run SCENARIO over ROS (lockstep), recorded to a
#                                        bag, with metrics.json, report.md and figures
#                                        (set-up: the venv, then `robotctl warm`)
#   bash scripts/dev.sh test [PYTEST ARGS]   set up, run the test suite
# plus `bash scripts/dev.sh lock` to regenerate requirements.lock from requirements.txt,
# `bash scripts/dev.sh test-oldest [PYTEST ARGS]` (the suite on Python 3.12 with the oldest
# supported versions, requirements-oldest.lock, in .venv-oldest), `setup-oldest` (that
# environment alone) and `lock-oldest`.
# Everything is installed into .venv (override with ROBOTCTL_VENV) from the pinned lock file.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
VENV=${ROBOTCTL_VENV:-.venv}
VENV_OLDEST=${ROBOTCTL_OLDEST_VENV:-.venv-oldest}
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

install() {  # VENV LOCK: the venv from the lock file and the package (editable), once
  [ -x "$1/bin/python" ] || make_venv "$1"
  touch "$1/COLCON_IGNORE"  # the venv holds ROS package.xml files colcon must not crawl
  local stamp
  stamp="$1/.installed-$(cat "$2" setup.py | sha256sum | cut -c1-16)"
  if [ ! -f "$stamp" ]; then
    # (--no-deps: the lock is the whole closure, resolved already; pip check proves it)
    pip "$1/bin/python" install -q --disable-pip-version-check --no-deps -r "$2"
    "$1/bin/python" -m pip check -q >/dev/null || { "$1/bin/python" -m pip check >&2; exit 1; }
    pip "$1/bin/python" install -q --disable-pip-version-check --no-deps \
      --no-build-isolation --use-pep517 -e .
    rm -f "$1"/.installed-* && touch "$stamp"
  fi
  export ROS_AUTOMATIC_DISCOVERY_RANGE=${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}
}

setup() {
  need_python
  install "$VENV" requirements.lock
}

python312() {  # the interpreter of the oldest-versions environment
  local c
  for c in "${PYTHON_OLDEST:-}" python3.12 "$HOME"/.pyenv/versions/3.12*/bin/python3.12; do
    if [ -n "$c" ] && "$c" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 12))' \
        2>/dev/null; then command -v "$c"; return; fi
  done
  echo "dev.sh: the oldest-versions environment needs CPython 3.12 (apt install python3.12" \
    "python3.12-venv, or set PYTHON_OLDEST=...)" >&2
  exit 1
}

setup_oldest() {  # .venv-oldest, on Python 3.12, from requirements-oldest.lock
  local py312
  py312=$(python312) || exit 1
  PY=$py312 install "$VENV_OLDEST" requirements-oldest.lock
}

lock_file() {  # REQUIREMENTS PYTHON OUT: resolve a requirements file into a pinned lock
  local tmp
  tmp=$(mktemp -d)
  "$2" -m venv "$tmp/venv"
  pip "$tmp/venv/bin/python" install -q --disable-pip-version-check --dry-run \
    --ignore-installed -r "$1" --report "$tmp/report.json"
  # index names from pip's resolution report (pip freeze would print the wheels' internal
  # distribution names, which for the ROS wheels are not the names the index serves)
  "$2" - "$tmp/report.json" "$("$2" -c 'import sys; print(*sys.version_info[:2], sep=".")')" \
    > "$3" <<'PYEOF'
import json, sys
items = json.load(open(sys.argv[1]))["install"]
print(f"# Full pinned closure, resolved by pip for CPython {sys.argv[2]} on Linux.")
print("# Regenerate: bash scripts/dev.sh lock (lock-oldest for requirements-oldest.lock)")
print("\n".join(sorted(f"{i['metadata']['name']}=={i['metadata']['version']}" for i in items)))
PYEOF
  rm -rf "$tmp"
}

case "${1:-}" in
  run)
    setup
    # the shipped scenarios' kernels compiled into the kernel cache, once per kernel version
    # (two minutes on a fresh 2-core machine; then the first simulate or run of each starts in
    # seconds; the test command leaves it out: the tests compile what they use)
    "$VENV/bin/robotctl" warm
    scenario=${2:-config/scara_rbfnn_fsmc.yaml}
    exec "$VENV/bin/robotctl" run "$scenario" "${@:3}"
    ;;
  test)
    shift
    if [ $# -gt 0 ]; then setup; exec "$VENV/bin/python" -m pytest "$@"; fi
    # 1. set up .venv, and beside it the oldest-versions environment (.venv-oldest; skipped
    #    where there is no Python 3.12; pip is one process, so each has a core), then its
    #    subset (its own kernel cache and DDS domains) at the lowest CPU priority: it takes
    #    what the suite leaves idle;
    # 2. the suite but its wall-clock tests, on every core (pytest-xdist);
    # 3. once the subset is done too, with the machine to themselves, the tests paced and
    #    judged by the wall clock (marker wallclock: realtime runs, the 1 kHz example driver,
    #    the watchdogs)
    # (the oldest versions run what they can break: the rule of docs/testing.md, test/oldest.py)
    subset="oldest and not wallclock and not claims and not compile_heavy"
    log=$(mktemp)
    if (python312) >/dev/null 2>&1; then
      ( { bash "${BASH_SOURCE[0]}" setup-oldest && echo "$SECONDS" > "$log.setup" && \
          ROBOTCTL_TEST_DOMAIN_BASE=51 ROBOTCTL_KERNEL_CACHE=$PWD/$VENV_OLDEST/kernels \
          nice -n 19 "$VENV_OLDEST/bin/python" -m pytest -q -p no:cacheprovider -n auto \
          --dist loadfile -m "$subset"; } > "$log" 2>&1; echo $? > "$log.rc" ) &
      oldest=$!
      trap 'kill "$oldest" 2>/dev/null || true' EXIT   # (a failed setup stops it too)
    else
      echo "dev.sh: no CPython 3.12 here: the oldest-versions subset is skipped" >&2
    fi
    setup
    rc=0
    t_setup=$SECONDS
    echo "== the suite but its wall-clock tests, on every core (set up in ${SECONDS} s)"
    "$VENV/bin/python" -m pytest -n auto --dist loadfile -m "not wallclock" || rc=$?
    t_suite=$SECONDS
    phases="set-up ${t_setup} s, the suite $((t_suite - t_setup)) s (done at ${t_suite} s)"
    if [ -n "${oldest:-}" ]; then
      wait "$oldest" || true     # (its status is in $log.rc)
      echo "== oldest supported versions (Python 3.12, requirements-oldest.lock):" \
        "pytest -m '$subset' (done at ${SECONDS} s)"
      tail -n 25 "$log"
      [ "$(cat "$log.rc")" = 0 ] || rc=1
      phases="$phases, the oldest versions done at ${SECONDS} s (set up at $(cat "$log.setup" \
        2>/dev/null || echo '?') s)"
      rm -f "$log" "$log.rc" "$log.setup"
    fi
    t_wall=$SECONDS
    echo "== the wall-clock tests, alone: pytest -m wallclock (from ${SECONDS} s)"
    "$VENV/bin/python" -m pytest -m wallclock || rc=$?
    echo "== done in ${SECONDS} s: $phases, the wall-clock tests $((SECONDS - t_wall)) s"
    exit $rc
    ;;
  setup-oldest)
    setup_oldest
    ;;
  test-oldest)
    setup_oldest
    shift
    exec "$VENV_OLDEST/bin/python" -m pytest "$@"
    ;;
  lock)
    need_python
    lock_file requirements.txt "$PY" requirements.lock
    ;;
  lock-oldest)
    py312=$(python312) || exit 1
    lock_file requirements-oldest.txt "$py312" requirements-oldest.lock
    ;;
  *)
    echo "usage: bash scripts/dev.sh run [SCENARIO [robotctl args]] | test [pytest args] |" \
      "test-oldest [pytest args] | setup-oldest | lock | lock-oldest" >&2
    exit 2
    ;;
esac
