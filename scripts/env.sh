# Source this file (bash or zsh) to use the project's environment in a shell:
#   source scripts/env.sh
# It puts .venv/bin first on PATH and sets what the ROS 2 nodes and builds need:
# AMENT_PREFIX_PATH / CMAKE_PREFIX_PATH (the venv is the ament prefix),
# LD_LIBRARY_PATH (the venv's lib/ and the wheels' ros_*.libs) and
# ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and ROS_LOG_DIR=<repo>/log/ros unless already set. Run
# scripts/setup.sh first (scripts/test.sh and scripts/demo.sh do that for you).
# Sourcing it twice adds nothing twice.

if [ -n "${BASH_SOURCE:-}" ]; then
  _touch_env_file="${BASH_SOURCE[0]}"
elif [ -n "${ZSH_VERSION:-}" ]; then
  _touch_env_file="${(%):-%x}"
else
  _touch_env_file="$0"
fi
_touch_repo="$(cd "$(dirname "$_touch_env_file")/.." && pwd)"
_touch_venv="$_touch_repo/.venv"

_touch_prepend() {  # _touch_prepend VAR DIR: put DIR first in the colon list VAR, once
  eval "_touch_cur=\"\${$1:-}\""
  case ":$_touch_cur:" in
    *":$2:"*) ;;
    *) eval "export $1=\"$2\${_touch_cur:+:\$_touch_cur}\"" ;;
  esac
}

if [ ! -x "$_touch_venv/bin/python" ] || [ ! -d "$_touch_venv/share/touch_msgs" ]; then
  echo "env.sh: $_touch_venv is not set up yet: run $_touch_repo/scripts/setup.sh" >&2
  unset _touch_env_file _touch_repo _touch_venv _touch_cur
  unset -f _touch_prepend
  return 1 2>/dev/null || exit 1
fi

export VIRTUAL_ENV="$_touch_venv"
_touch_prepend PATH "$_touch_venv/bin"
_touch_prepend AMENT_PREFIX_PATH "$_touch_venv"
_touch_prepend CMAKE_PREFIX_PATH "$_touch_venv"
for _touch_libs in "$_touch_venv"/lib/python3.12/site-packages/ros_*.libs; do
  [ -d "$_touch_libs" ] && _touch_prepend LD_LIBRARY_PATH "$_touch_libs"
done
_touch_prepend LD_LIBRARY_PATH "$_touch_venv/lib"
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
export ROS_LOG_DIR="${ROS_LOG_DIR:-$_touch_repo/log/ros}"  # node logs stay in the checkout, not ~/.ros
export TOUCH_REPO="$_touch_repo"

unset _touch_env_file _touch_repo _touch_venv _touch_cur _touch_libs
unset -f _touch_prepend
