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
launch/sim.launch.py without DDS: what its OpaqueFunction starts for given arguments.

The launch's own function runs on a plain LaunchContext; the package lookup and
launch_ros' Node are replaced, so robot_state_publisher can be "installed" here (it is
not, and test_ros2_cli's launch only sees the message then) and nothing is started.
"""

import os

from crimp_twin import layouts
from crimp_twin.config import load_tool
from helpers import module_at
import pytest

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SIM_YAML = os.path.join(REPO, 'config', 'sim.yaml')


class FakeNode:
    """Stands for launch_ros.actions.Node: keeps what the launch passes."""

    def __init__(self, **kwargs):
        self.kwargs = kwargs


@pytest.fixture
def sim_launch():
    # (without the launch package, `launch` is this repository's launch/ folder)
    if not hasattr(pytest.importorskip('launch', reason='the launch package is not installed'),
                   'LaunchDescription'):
        pytest.skip('the launch package is not installed (../shared/ros-tools, make venv)')
    return module_at(os.path.join('launch', 'sim.launch.py'), 'sim_launch')


def nodes(mod, monkeypatch, *, installed, **args):
    """Run the launch's function with ``args`` over the defaults; return its actions."""
    from ament_index_python.packages import PackageNotFoundError
    from launch import LaunchContext

    def share(name):
        if name == 'robot_state_publisher' and installed:
            return '/opt/ros/kilted/share/robot_state_publisher'
        raise PackageNotFoundError(name)
    monkeypatch.setattr(mod, 'get_package_share_directory', share)
    monkeypatch.setattr(mod, 'Node', FakeNode)
    context = LaunchContext()
    for name, default, _ in mod.ARGUMENTS:
        context.launch_configurations[name] = args.pop(name, SIM_YAML if default is None
                                                       else default)
    assert args == {}, 'not launch arguments: %s' % args
    return mod._nodes(context)


def by_executable(actions):
    return {a.kwargs['executable']: a for a in actions if isinstance(a, FakeNode)}


def test_robot_state_publisher_gets_the_urdf_of_the_namespace(sim_launch, monkeypatch):
    actions = nodes(sim_launch, monkeypatch, installed=True, namespace='t1',
                    robot_state_publisher='true')
    found = by_executable(actions)
    assert sorted(found) == ['robot_state_publisher', 'sim']
    rsp = found['robot_state_publisher'].kwargs
    assert rsp['package'] == 'robot_state_publisher' and rsp['namespace'] == 't1'
    (params,) = rsp['parameters']
    assert params['robot_description'] == layouts.urdf(load_tool(), 't1')
    assert params['use_sim_time'] is False
    assert 'frame_id' not in found['sim'].kwargs['parameters'][1]  # the node's own default


def test_without_robot_state_publisher_the_launch_says_so(sim_launch, monkeypatch):
    from launch import LaunchContext
    from launch.actions import LogInfo
    from launch.utilities import perform_substitutions
    actions = nodes(sim_launch, monkeypatch, installed=False, namespace='t1',
                    robot_state_publisher='true')
    assert list(by_executable(actions)) == ['sim']
    (log,) = [a for a in actions if isinstance(a, LogInfo)]
    msg = perform_substitutions(LaunchContext(), log.msg)
    assert 'robot_state_publisher is not installed' in msg and 'not started' in msg
    # and by default it is not asked for at all
    actions = nodes(sim_launch, monkeypatch, installed=True, namespace='t1')
    assert list(by_executable(actions)) == ['sim'] and len(actions) == 1


@pytest.mark.parametrize('section', ['/**', '/t1/crimp_twin', 't1/crimp_twin'])
def test_the_urdf_follows_the_frame_id_of_the_parameter_file(sim_launch, monkeypatch,
                                                             tmp_path, section):
    params = tmp_path / 'mine.yaml'
    params.write_text('%s:\n  ros__parameters:\n    frame_id: cell_tool\n' % section)
    actions = nodes(sim_launch, monkeypatch, installed=True, namespace='t1',
                    robot_state_publisher='true', params_file=str(params))
    rsp = by_executable(actions)['robot_state_publisher'].kwargs
    assert rsp['parameters'][0]['robot_description'] == layouts.urdf(load_tool(), 'cell_tool')
    # another node's section is not the twin's
    params.write_text('/t2/crimp_twin:\n  ros__parameters:\n    frame_id: cell_tool\n')
    actions = nodes(sim_launch, monkeypatch, installed=True, namespace='t1',
                    robot_state_publisher='true', params_file=str(params))
    rsp = by_executable(actions)['robot_state_publisher'].kwargs
    assert rsp['parameters'][0]['robot_description'] == layouts.urdf(load_tool(), 't1')


def test_the_frame_id_argument_goes_to_the_node_and_the_urdf(sim_launch, monkeypatch,
                                                             tmp_path):
    params = tmp_path / 'mine.yaml'
    params.write_text('/**:\n  ros__parameters:\n    frame_id: from_the_file\n')
    actions = nodes(sim_launch, monkeypatch, installed=True, namespace='t1',
                    robot_state_publisher='true', params_file=str(params),
                    frame_id='arm_tool')
    found = by_executable(actions)
    assert found['sim'].kwargs['parameters'] == [str(params), {'use_sim_time': False,
                                                               'frame_id': 'arm_tool'}]
    assert found['robot_state_publisher'].kwargs['parameters'][0]['robot_description'] == \
        layouts.urdf(load_tool(), 'arm_tool')


def test_the_battery_source_argument_goes_to_the_node(sim_launch, monkeypatch):
    found = by_executable(nodes(sim_launch, monkeypatch, installed=True, namespace='t1',
                                battery_source='ideal'))
    assert found['sim'].kwargs['parameters'] == [SIM_YAML, {'use_sim_time': False,
                                                            'battery_source': 'ideal'}]
    # left empty, the parameter file's (config/sim.yaml: the pack)
    found = by_executable(nodes(sim_launch, monkeypatch, installed=True, namespace='t1'))
    assert 'battery_source' not in found['sim'].kwargs['parameters'][1]
