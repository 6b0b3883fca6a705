#!/usr/bin/env bash
# Run the test suite: sets up the environment when needed (scripts/setup.sh), runs ruff
# (check and format --check, failing on any finding), then pytest.
#   scripts/test.sh                  every test in test/ except those marked slow
#   scripts/test.sh -m slow          only the slow ones;  scripts/test.sh -m ""  all of them
#   scripts/test.sh test/test_x.py -k name -x    any pytest arguments
#   TOUCH_TEST_TIMEOUT=S scripts/test.sh         bound each test to S seconds (default 1200)
# Works from any directory. Exits non-zero when a test fails or when no test ran.
set -euo pipefail
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"

TOUCH_SETUP_QUIET=1 "$REPO/scripts/setup.sh"
# shellcheck source=env.sh
source "$REPO/scripts/env.sh"
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST  # tests never leave this machine

# Paths among the arguments are relative to the caller's directory: make them absolute,
# since pytest runs from the repository. Without any, the suite is test/.
args=()
have_path=0
for a in "$@"; do
  if [[ "$a" != -* && -e "${a%%::*}" ]]; then
    case "$a" in /*) ;; *) a="$PWD/$a" ;; esac
    have_path=1
  fi
  args+=("$a")
done
[[ $have_path == 1 ]] || args+=("$REPO/test")
cd "$REPO"

# Lint and format first: any finding fails the run (configuration: ruff.toml).
ruff check .
ruff format --check .

# Every test is bounded: a hang fails the run with every thread's stack instead of using up
# CI's time. 1200 s is about 5 x the slowest test (the fresh set-up test, 246 s alone).
set +e
python -m pytest -m "not slow" -ra --timeout="${TOUCH_TEST_TIMEOUT:-1200}" --timeout-method=thread "${args[@]}"
rc=$?
set -e
if [[ $rc == 5 ]]; then
  echo "[test] ERROR: pytest collected no tests (exit 5): nothing was tested" >&2
fi
exit $rc
