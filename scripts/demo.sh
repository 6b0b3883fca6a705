#!/usr/bin/env bash
# The main demo. PLACEHOLDER (issue 2): proves the environment (ROS 2 Jazzy from the venv,
# the touch_msgs interfaces, the console scripts); the touch-localization demo arrives
# with issue 5. Works from any directory.
set -euo pipefail
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$REPO/scripts/setup.sh"
# shellcheck source=env.sh
source "$REPO/scripts/env.sh"
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$(( $$ % 100 + 1 ))}"

python - <<'PY'
import importlib.metadata as md
import os
import subprocess
import sys
import time

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.serialization import deserialize_message, serialize_message
from touch_msgs.action import Localize
from touch_msgs.msg import Contact, ProbeTarget, SearchState

print(f"Python {sys.version.split()[0]}, rclpy {md.version('ros-jazzy-rclpy')}, "
      f"ROS_DOMAIN_ID={os.environ['ROS_DOMAIN_ID']}, discovery {os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE']}")
goal = Localize.Goal(map_name='audio_socket', method='alg1', max_touches=20)
assert deserialize_message(serialize_message(goal), Localize.Goal) == goal
print('touch_msgs: ProbeTarget, Contact, SearchState, Localize built and serializable')

# Start the two node placeholders, see them in the ROS graph, stop them with SIGINT.
procs = {name: subprocess.Popen([os.path.join(os.path.dirname(sys.executable), name)])
         for name in ('sim_node', 'localizer_node')}
rclpy.init()
node = rclpy.create_node('demo_observer')
executor = SingleThreadedExecutor()
executor.add_node(node)
deadline = time.monotonic() + 30
while not set(procs) <= set(node.get_node_names()) and time.monotonic() < deadline:
    executor.spin_once(timeout_sec=0.1)
seen = sorted(set(procs) & set(node.get_node_names()))
for proc in procs.values():
    proc.send_signal(2)
codes = {name: proc.wait(timeout=20) for name, proc in procs.items()}
executor.shutdown()
node.destroy_node()
rclpy.try_shutdown()
print(f'nodes seen in the ROS graph: {seen}; exit codes after SIGINT: {codes}')
if seen != sorted(procs) or any(codes.values()):
    sys.exit('demo: the environment is NOT working')
print('Environment OK. The touch-localization demo (sim + localizer + action goal) arrives with issue 5.')
PY
