#!/usr/bin/env bash
# Run the localizer (localizer_node, the touch_msgs/action/Localize server) from a params file,
# for a robot stack of your own: it publishes /touch/probe_target and expects one
# /touch/contact per target (same target_id), in the robot frame fr3_link0.
#
#   scripts/run_localizer.sh [PARAMS.yaml] [ROS args...]
#   scripts/run_localizer.sh                                   # config/localizer.yaml
#   scripts/run_localizer.sh config/localizer.yaml -p force_threshold:=5.0
#
# Then send goals with touch-localize (or the Python client, touch_localizer.ros.client).
# Discovery stays on this machine (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST) unless you set it;
# set ROS_DOMAIN_ID to keep runs apart. Stop with Ctrl-C (or SIGTERM).
set -euo pipefail
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
PARAMS="$REPO/config/localizer.yaml"
if [[ $# -gt 0 && "$1" != -* ]]; then
  PARAMS="$1"
  shift
fi
if [[ ! -f "$PARAMS" ]]; then
  echo "run_localizer.sh: error: params file '$PARAMS' not found" >&2
  exit 2
fi
if [[ ! -x "$REPO/.venv/bin/localizer_node" ]]; then
  echo "run_localizer.sh: error: $REPO/.venv is not set up: run scripts/setup.sh first" >&2
  exit 2
fi
# shellcheck source=/dev/null
source "$REPO/scripts/env.sh"
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
exec localizer_node --ros-args --params-file "$PARAMS" "$@"
