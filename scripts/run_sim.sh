#!/usr/bin/env bash
# Run the simulated FR3 with a touch probe (sim_node) from a params file.
#
#   scripts/run_sim.sh [PARAMS.yaml] [ROS args...]
#   scripts/run_sim.sh                                  # config/sim.yaml
#   scripts/run_sim.sh config/sim.yaml -p seed:=3 -p real_time_factor:=1.0
#   scripts/run_sim.sh -p map_name:=stepped_block -p render:=true
#
# Parameters: see config/sim.yaml (map, placement: guess/base_height/yaw/seed, tip radius,
# real_time_factor (0 = as fast as possible), render, gains, error knobs).
# Discovery stays on this machine (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST); set
# ROS_DOMAIN_ID to keep runs apart. Stop with Ctrl-C (or SIGTERM).
set -euo pipefail
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
PARAMS="$REPO/config/sim.yaml"
if [[ $# -gt 0 && "$1" != -* ]]; then
  PARAMS="$1"
  shift
fi
if [[ ! -f "$PARAMS" ]]; then
  echo "run_sim.sh: error: params file '$PARAMS' not found" >&2
  exit 2
fi
if [[ ! -x "$REPO/.venv/bin/sim_node" ]]; then
  echo "run_sim.sh: error: $REPO/.venv is not set up: run scripts/setup.sh first" >&2
  exit 2
fi
# shellcheck source=/dev/null
source "$REPO/scripts/env.sh"
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
exec sim_node --ros-args --params-file "$PARAMS" "$@"
