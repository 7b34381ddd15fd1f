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

"""The packaged layouts and URDF name only what the node publishes, as it names it."""

import json
import os
import xml.etree.ElementTree as ET

from crimp_twin import layouts, streams
from crimp_twin.bag.topics import TOPICS
from crimp_twin.config import DEFAULT_CONNECTOR

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# every topic the node publishes (relative names, here in the root namespace)
PUBLISHED = ({t.name for t in TOPICS if t.role == 'output'}
             | {'/diagnostics', '/motor_current_stamped', '/energy_stamped'})


def foxglove_topics(node):
    """Yield the topic of every message path (``/topic.field``) in a Foxglove layout."""
    if isinstance(node, dict):
        for key, value in node.items():
            if key in ('value', 'topicPath', 'topicToRender') and isinstance(value, str):
                yield value.split('.')[0]
            else:
                yield from foxglove_topics(value)
    elif isinstance(node, list):
        for item in node:
            yield from foxglove_topics(item)


def test_foxglove_layout_names_published_topics_and_shows_the_essentials():
    with open(os.path.join(REPO, 'layouts', 'foxglove.json'), encoding='utf-8') as fh:
        layout = json.load(fh)
    topics = {t for t in foxglove_topics(layout['configById'])
              if not t.startswith(layouts.FOXGLOVE_SCRIPT_PREFIX)}
    assert topics <= PUBLISHED, topics - PUBLISHED
    assert {'/ram', '/motor_current_stamped', '/energy_stamped', '/tool_state'} <= topics
    # every panel placed in the layout is configured, and the other way round
    placed = set()

    def walk(node):
        if isinstance(node, str):
            placed.add(node)
        else:
            walk(node['first'])
            walk(node['second'])
    walk(layout['layout'])
    assert placed == set(layout['configById'])


def test_plotjuggler_layout_names_published_topics():
    root = ET.parse(os.path.join(REPO, 'layouts', 'plotjuggler.xml')).getroot()
    curves = [c.get('name') for c in root.iter('curve')]
    assert curves
    maths = {s.get('name'): s.find('linked_source').text
             for s in root.iter('snippet')}
    for curve in curves:
        source = maths.get(curve, curve)  # a custom series plots its linked source
        assert any(source.startswith(topic + '/') for topic in PUBLISHED), curve
    selected = root.find(".//plugin[@ID='ROS2 Topic Subscriber']/selected_topics")
    chosen = set(selected.get('value').split(';'))
    assert chosen <= PUBLISHED, chosen - PUBLISHED
    # every plugin named is the ROS 2 streamer (there is no 'DataStreamer 1')
    assert [p.get('ID') for p in root.iter('plugin')] == ['ROS2 Topic Subscriber']
    # JointState arrays are named TOPIC/JOINT/FIELD: the joint is the node's
    assert '/ram/ram/position' in curves and 'ram' in streams.JOINTS


def test_urdf_has_the_frame_and_the_joints_of_joint_states():
    root = ET.parse(os.path.join(REPO, 'urdf', 'crimp_twin.urdf')).getroot()
    joints = {j.get('name'): j for j in root.iter('joint')}
    assert tuple(joints) == streams.JOINTS
    assert joints['ram'].get('type') == 'prismatic'
    links = {link.get('name') for link in root.iter('link')}
    # the tool body is the node's default frame in the root namespace
    assert streams.default_frame_id('/', 'crimp_twin') in links
    assert joints['ram'].find('parent').get('link') == 'crimp_twin'
    assert float(joints['ram'].find('limit').get('upper')) > 0.0


def test_the_packaged_views_are_the_generated_ones_for_the_root_namespace(tool):
    files = layouts.render(tool, '')
    for name, folder in ((layouts.URDF, 'urdf'), (layouts.FOXGLOVE, 'layouts'),
                         (layouts.PLOTJUGGLER, 'layouts')):
        with open(os.path.join(REPO, folder, name), encoding='utf-8') as fh:
            assert fh.read() == files[name], '%s/%s: run crimp-twin layout' % (folder, name)


def test_layouts_for_a_namespace_name_its_topics_frames_and_urdf(tool, tmp_path):
    from crimp_twin.cli import layout
    assert layout.main(['--namespace', 't1', '--out', str(tmp_path)]) == 0
    published = {'/t1' + name for name in PUBLISHED if name != '/diagnostics'}
    published |= {'/diagnostics', '/t1/robot_description'}  # (robot_state_publisher's)
    fox = json.loads((tmp_path / layouts.FOXGLOVE).read_text())
    topics = set(foxglove_topics(fox['configById']))
    scripts = {t for t in topics if t.startswith(layouts.FOXGLOVE_SCRIPT_PREFIX)}
    assert topics - scripts <= published, topics - scripts - published
    # the gauge-bar script reads the namespaced pressures and writes what the plot shows
    source = fox['userNodes']['crimp-twin-gauge-bar']['sourceCode']
    assert all('"/t1/%s"' % p in source for p in layouts.PRESSURES)
    assert scripts == {'/studio_script/t1/gauge_bar'} and '/studio_script/t1/gauge_bar' in source
    urdf_layer = fox['configById']['3D!tool']['layers']['crimp-twin-urdf']
    assert urdf_layer['layerId'] == 'foxglove.Urdf'
    assert urdf_layer['topic'] == '/t1/robot_description'
    assert fox['configById']['3D!tool']['followTf'] == 't1'
    pj = ET.parse(tmp_path / layouts.PLOTJUGGLER).getroot()
    chosen = set(pj.find('.//selected_topics').get('value').split(';'))
    assert chosen <= published and '/t1/ram' in chosen
    for snippet in pj.iter('snippet'):
        assert snippet.find('linked_source').text.split('/fluid_pressure')[0] in published
        assert '101325' in snippet.find('function').text
    # the frames: the node's frame_id under /t1 is the URDF's root, the links below it
    frame = streams.default_frame_id('/t1', 'crimp_twin')
    root = ET.parse(tmp_path / layouts.URDF).getroot()
    links = [link.get('name') for link in root.iter('link')]
    assert links == [frame, frame + '/ram_link', frame + '/motor_link']
    assert layout.main(['--namespace', '9bad', '--out', str(tmp_path)]) == 2


def test_urdf_limits_cover_what_the_node_publishes_and_every_link_has_an_inertial(tool):
    from crimp_twin.model.stepper import Stepper
    root = ET.parse(os.path.join(REPO, 'urdf', 'crimp_twin.urdf')).getroot()
    for link in root.iter('link'):
        inertial = link.find('inertial')
        assert inertial is not None and float(inertial.find('mass').get('value')) > 0
    limit = {j.get('name'): {k: float(v) for k, v in j.find('limit').attrib.items()}
             for j in root.iter('joint')}
    seen = {'ram_position_m': [], 'ram_velocity_m_s': [], 'ram_force_n': [],
            'motor_speed_rad_s': [], 'motor_torque_nm': []}
    # the fastest ram (no load: a free advance to the stroke end) and the hardest crimp
    # (the sensor's full scale as the cutoff), each pressed, released and retracted
    for connector, cutoff in (('no_load', None), (DEFAULT_CONNECTOR,
                                                  tool.electronics.sensor_range_pa)):
        stepper = Stepper(tool, connector, voltage_v=tool.battery.max_voltage_v,
                          cutoff_pressure_pa=cutoff)
        for trigger, retract, seconds in ((True, False, 14.0), (False, True, 3.0)):
            stepper.set_input(trigger=trigger, retract=retract)
            end = stepper.t + seconds
            while stepper.t < end:
                stepper.step_until(stepper.t + 0.002)
                out = stepper.outputs()
                for key, values in seen.items():
                    values.append(out[key])
    ram, motor = limit['ram'], limit['motor']
    assert ram['lower'] <= min(seen['ram_position_m'])
    assert max(seen['ram_position_m']) <= ram['upper']
    assert max(map(abs, seen['ram_velocity_m_s'])) <= ram['velocity']
    assert max(map(abs, seen['ram_force_n'])) <= ram['effort']
    assert max(map(abs, seen['motor_speed_rad_s'])) <= motor['velocity']
    assert max(map(abs, seen['motor_torque_nm'])) <= motor['effort']
    # the free advance is the one that reaches the 0.42 m/s region
    assert max(map(abs, seen['ram_velocity_m_s'])) > 0.05


# issue 29 item 10: what ROS refuses, the layouts refuse (rclpy's own rules, the reference)
NAMESPACES = ['t1', '/t1/', 'a/b_c/_d9', 'a__b', 'ñ/日本', '9bad', 'a//b', 'a-b', 'a.b',
              'x' * 224, 'x' * 225, 'x' * 100000, 'a/' + 'b' * 222, 'a/' + 'b' * 223]


def test_a_namespace_is_what_rclpy_accepts_for_every_topic_of_the_layouts():
    from rclpy.exceptions import InvalidNamespaceException, InvalidTopicNameException
    from rclpy.validate_full_topic_name import validate_full_topic_name
    from rclpy.validate_namespace import validate_namespace
    accepted = []
    for ns in NAMESPACES:
        absolute = '/' + ns.strip('/')
        try:
            validate_namespace(absolute)
            for name in layouts.topics('').values():
                validate_full_topic_name(absolute + name)
            ros = True
        except (InvalidNamespaceException, InvalidTopicNameException):
            ros = False
        try:
            ours = layouts.namespace_prefix(ns) == absolute
        except ValueError as exc:
            ours = False
            assert len(str(exc)) < 300 and '\n' not in str(exc)
        assert ours == ros, ns[:60]
        accepted.append(ros)
    assert accepted == [True] * 4 + [False] * 5 + [True, False, False, True, False]


def test_layout_out_creates_the_folder_and_refuses_a_bad_namespace_in_one_line(
        tmp_path, capsys):
    from crimp_twin.cli import layout
    out = tmp_path / 'new' / 'views'
    assert layout.main(['--namespace', 't1', '--out', str(out)]) == 0
    assert sorted(os.listdir(str(out))) == sorted([layouts.FOXGLOVE, layouts.PLOTJUGGLER,
                                                   layouts.URDF])
    capsys.readouterr()
    for ns, words in (('ñ/日本', "'ñ' is not an ASCII letter, digit or _"),
                      ('x' * 100000, '100001 characters, over the 225')):
        assert layout.main(['--namespace', ns, '--out', str(tmp_path / 'no')]) == 2
        err = capsys.readouterr().err
        assert err.count('\n') == 1 and words in err and len(err) < 300, err[:300]
        assert not os.path.exists(str(tmp_path / 'no'))
    (tmp_path / 'file').write_text('x')
    assert layout.main(['--out', str(tmp_path / 'file')]) == 2
    assert 'exists and is not a folder' in capsys.readouterr().err


def test_the_bag_writers_float64stamped_is_the_interface_packages():
    """The definition the bag writer registers is crimp_twin_interfaces' own .msg."""
    from crimp_twin.bag import topics
    path = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                        'crimp_twin_interfaces', 'msg', 'Float64Stamped.msg')
    with open(path, encoding='utf-8') as fh:
        lines = [line for line in fh.read().splitlines() if line and not line.startswith('#')]
    assert '\n'.join(lines) + '\n' == topics.FLOAT64_STAMPED_DEFINITION
