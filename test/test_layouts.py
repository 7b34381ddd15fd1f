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

from crimp_twin import streams
from crimp_twin.bag.topics import TOPICS

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# every topic the node publishes (relative names, here in the root namespace)
PUBLISHED = {t.name for t in TOPICS if t.role == 'output'} | {'/diagnostics'}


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
    topics = set(foxglove_topics(layout['configById']))
    assert topics <= PUBLISHED, topics - PUBLISHED
    assert {'/pump_pressure', '/cylinder_pressure', '/ram', '/motor_current', '/energy',
            '/tool_state'} <= topics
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
    for curve in curves:
        assert any(curve.startswith(topic + '/') for topic in PUBLISHED), curve
    selected = root.find(".//plugin[@ID='ROS2 Topic Subscriber']/selected_topics")
    chosen = set(selected.get('value').split(';'))
    assert chosen <= PUBLISHED, chosen - PUBLISHED
    assert {c for c in chosen if any(curve.startswith(c + '/') for curve in curves)}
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
