# Copyright 2026 crimp_twin contributors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

# The ROS 2 environment of the `make venv` virtualenv, as a ROS install's setup.bash
# gives it. `make venv` copies this file to .venv/setup.bash; use it as
#
#     source .venv/setup.bash
#
# It activates the venv, puts the venv prefix on AMENT_PREFIX_PATH (the ROS 2 wheels
# keep their ament index there: `ros2 interface`, `ros2 launch` and `ros2 run` find their
# packages by it) and, when the checkout beside the venv has a colcon install/ (make
# build), sources install/setup.bash, which keeps the venv prefix behind the workspace.
# Discovery settings stay yours (docs/install.md, "Network and security").

_crimp_twin_venv="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
# shellcheck disable=SC1091
. "$_crimp_twin_venv/bin/activate"
case ":${AMENT_PREFIX_PATH:-}:" in
  *":$_crimp_twin_venv:"*) ;;
  *) export AMENT_PREFIX_PATH="$_crimp_twin_venv${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}" ;;
esac
# ROS_DISTRO and ROS_VERSION, which a ROS install's ros_environment package sets and ROS
# tools and users read: the wheels carry no ros_environment, so the distribution is read
# from the installed rclpy wheel, whose major version each distribution has its own of
# (REP 2000 release tables: rclpy 3 Humble, 4 Iron, 7 Jazzy, 9 Kilted, 10 Rolling); a
# value set already (a sourced ROS install) stays.
if [ -z "${ROS_DISTRO:-}" ]; then
  _crimp_twin_distro="$("$_crimp_twin_venv/bin/python" -c '
import importlib.metadata as m
try:
    major = int(m.version("rclpy").split(".")[0])
except (m.PackageNotFoundError, ValueError):
    major = None
print({3: "humble", 4: "iron", 7: "jazzy", 9: "kilted", 10: "rolling"}.get(major, ""))
' 2>/dev/null)"
  if [ -n "$_crimp_twin_distro" ]; then
    export ROS_DISTRO="$_crimp_twin_distro" ROS_VERSION=2
  fi
  unset _crimp_twin_distro
fi
if [ -z "${ROS_VERSION:-}" ] && [ -n "${ROS_DISTRO:-}" ]; then
  export ROS_VERSION=2
fi
if [ -f "$_crimp_twin_venv/../install/setup.bash" ]; then
  # shellcheck disable=SC1091
  . "$_crimp_twin_venv/../install/setup.bash"
fi
unset _crimp_twin_venv
