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

"""
Start the crimper twin, and optionally the scripted operator, under one namespace.

    ros2 launch crimp_twin sim.launch.py namespace:=tool1 publish_rate_hz:=200 operator:=true
    ros2 launch crimp_twin sim.launch.py namespace:=t1 robot_state_publisher:=true
    ros2 launch crimp_twin sim.launch.py battery_source:=ideal   # the paper's reading

With ``robot_state_publisher:=true`` the URDF of the tool, its frames under the node's
frame_id (``crimp_twin.layouts.urdf``: tool body FRAME, links FRAME/ram_link and
FRAME/motor_link), goes to robot_state_publisher in the same namespace, which publishes
NAMESPACE/robot_description and /tf from the node's joint_states; where robot_state_publisher
is not installed the launch says so and starts the twin alone.  The node's frame_id is
``frame_id:=`` when given (passed to the node), else the parameter file's (its ``/**`` or
``/NAMESPACE/crimp_twin`` section), else the node's default (the namespace).

An argument left empty leaves the value of the ROS parameter file (``params_file``,
default: the installed config/sim.yaml) in force.
"""

import os

from ament_index_python.packages import get_package_share_directory, PackageNotFoundError
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, LogInfo, OpaqueFunction
from launch_ros.actions import Node

PACKAGE = 'crimp_twin'
ARGUMENTS = (
    ('namespace', '', 'namespace of the node (and the operator); empty: the root'),
    ('params_file', None, 'ROS parameter file of the node (keyed /**)'),
    ('tool_params_file', '', 'tool parameter file (YAML); empty: the packaged M18 file'),
    ('use_sim_time', 'false', 'follow /clock instead of the system clock'),
    ('record_bag', '', 'record inputs and outputs into this new bag folder; empty: off'),
    ('publish_rate_hz', '', 'timer rate [Hz]; empty: the parameter file'),
    ('battery_source', '', "pack, topic or ideal (docs/node.md); empty: the parameter file's"),
    ('managed', 'false', 'start the lifecycle node sim_managed (unconfigured) instead of sim'),
    ('operator', 'false', 'also start the scripted operator'),
    ('crimps', '1', 'crimps the operator makes'),
    ('robot_state_publisher', 'false',
     'also start robot_state_publisher with the URDF of this namespace (where installed)'),
    ('frame_id', '', "header frame of the node's streams and root link of the URDF; empty: "
                     'the parameter file, else the namespace (crimp_twin in the root)'),
)
NODE_NAME = 'crimp_twin'


def _true(text):
    if text.lower() not in ('true', 'false'):
        raise ValueError('expected true or false, got %r' % text)
    return text.lower() == 'true'


def _nodes(context):
    arg = {name: context.launch_configurations[name] for name, _, _ in ARGUMENTS}
    overrides = {'use_sim_time': _true(arg['use_sim_time'])}
    if arg['tool_params_file']:
        overrides['params_file'] = arg['tool_params_file']
    if arg['record_bag']:
        overrides['record_bag'] = arg['record_bag']
    if arg['publish_rate_hz']:
        overrides['publish_rate_hz'] = float(arg['publish_rate_hz'])
    if arg['battery_source']:  # (the node checks the word: one line and exit 2)
        overrides['battery_source'] = arg['battery_source']
    if arg['frame_id']:
        overrides['frame_id'] = arg['frame_id']
    nodes = [Node(package=PACKAGE, executable='sim_managed' if _true(arg['managed']) else 'sim',
                  name=NODE_NAME, namespace=arg['namespace'], output='screen',
                  parameters=[arg['params_file'], overrides])]
    if _true(arg['robot_state_publisher']):
        nodes.append(_robot_state_publisher(arg))
    if _true(arg['operator']):
        nodes.append(Node(package=PACKAGE, executable='operator', namespace=arg['namespace'],
                          output='screen', arguments=['--crimps', arg['crimps']],
                          parameters=[{'use_sim_time': overrides['use_sim_time']}]))
    return nodes


def _robot_state_publisher(arg):
    """Return robot_state_publisher with the tool's URDF for this namespace, or a message."""
    try:
        get_package_share_directory('robot_state_publisher')
    except PackageNotFoundError:
        return LogInfo(msg='robot_state_publisher:=true, but robot_state_publisher is not '
                           'installed (apt install ros-$ROS_DISTRO-robot-state-publisher): '
                           'not started; the twin runs without /tf')
    from crimp_twin import layouts
    from crimp_twin.config import load_tool
    tool = load_tool(arg['tool_params_file'] or None)
    frame = layouts.frame_for(arg['namespace'], arg['frame_id'] or _file_frame_id(arg))
    return Node(package='robot_state_publisher', executable='robot_state_publisher',
                namespace=arg['namespace'], output='screen',
                parameters=[{'robot_description': layouts.urdf(tool, frame),
                             'use_sim_time': _true(arg['use_sim_time'])}])


def _file_frame_id(arg):
    """Return the frame_id the parameter file gives the node, or None."""
    from crimp_twin.config import ParamError, read_yaml
    try:
        doc = read_yaml(arg['params_file'])
    except ParamError:
        return None  # the node reports the file's problem itself
    full = '/' + '/'.join(n for n in (arg['namespace'].strip('/'), NODE_NAME) if n)
    found = None
    for key in ('/**', full.lstrip('/'), full):  # the node's own section wins, as in rclpy
        section = doc.get(key) if isinstance(doc, dict) else None
        params = section.get('ros__parameters') if isinstance(section, dict) else None
        if isinstance(params, dict) and params.get('frame_id'):
            found = str(params['frame_id'])
    return found


def generate_launch_description():
    default_params = os.path.join(get_package_share_directory(PACKAGE), 'config', 'sim.yaml')
    return LaunchDescription(
        [DeclareLaunchArgument(name, default_value=default_params if value is None else value,
                               description=text) for name, value, text in ARGUMENTS]
        + [OpaqueFunction(function=_nodes)])
