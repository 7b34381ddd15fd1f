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
The views of a twin under a namespace: its URDF, a Foxglove and a PlotJuggler layout.

Free of ROS.  One rule names the frames: the node's ``frame_id`` (its namespace without
slashes, or the node name in the root namespace, ``streams.default_frame_id``) is the
URDF's root link, and the other links are ``FRAME/ram_link`` and ``FRAME/motor_link``; so
several tools can share one ``/tf`` (robot_state_publisher publishes there).  The layouts
name the topics under the namespace, plot pressures in gauge bar (the unit of the paper's
figures) and show the URDF in Foxglove's 3D panel (from ``NAMESPACE/robot_description``,
which robot_state_publisher publishes).  The packaged ``urdf/`` and ``layouts/`` files are
these for the root namespace (``crimp-twin layout --out layouts``).
"""

import json
import os
import xml.etree.ElementTree as ET

from . import streams

PRESSURES = ('pump_pressure', 'cylinder_pressure', 'pressure_sensor')
FOXGLOVE = 'foxglove.json'
PLOTJUGGLER = 'plotjuggler.xml'
URDF = 'crimp_twin.urdf'
# PlotJuggler's ROS 2 streamer (plotjuggler-ros-plugins: DataStreamROS2::name())
PLOTJUGGLER_STREAMER = 'ROS2 Topic Subscriber'
# the node's topics the layouts show (relative names)
_NAMES = PRESSURES + ('ram', 'motor', 'joint_states', 'motor_current_stamped',
                      'energy_stamped', 'battery', 'tool_state', 'robot_description')
# Foxglove's script output topics start here (they are not the node's)
FOXGLOVE_SCRIPT_PREFIX = '/studio_script/'


# rmw's limits (rmw/validate_namespace.h, validate_full_topic_name.h): a topic name has at
# most RMW_TOPIC_MAX_NAME_LENGTH characters, a namespace two fewer
TOPIC_MAX_LENGTH = 247
NAMESPACE_MAX_LENGTH = TOPIC_MAX_LENGTH - 2
_ASCII_WORD = frozenset('abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_')


def namespace_prefix(namespace):
    """
    Return '/t1' for 't1', '/t1' or '/t1/'; '' for the root namespace.

    rcl's rules (rmw_validate_namespace): parts of ASCII letters, digits and _, none empty or
    starting with a digit, at most NAMESPACE_MAX_LENGTH characters in all, and every topic of
    the layouts at most TOPIC_MAX_LENGTH; ValueError saying which rule ``namespace`` breaks.
    """
    ns = (namespace or '').strip('/')
    shown = namespace if len(namespace or '') <= 60 else namespace[:40] + '...'
    for part in ns.split('/') if ns else ():
        if not part:
            raise ValueError('namespace %r: an empty part (a repeated /)' % shown)
        if not set(part) <= _ASCII_WORD:
            raise ValueError('namespace %r: %r is not an ASCII letter, digit or _ (ROS names '
                             'allow no others)' % (shown, next(c for c in part
                                                               if c not in _ASCII_WORD)))
        if part[0].isdigit():
            raise ValueError('namespace %r: the part %r starts with a digit' % (shown, part))
    longest = max(len(name) for name in _NAMES)
    if len(ns) + 1 > NAMESPACE_MAX_LENGTH or len(ns) + 2 + longest > TOPIC_MAX_LENGTH:
        raise ValueError('namespace %r: %d characters, over the %d that leave its topics '
                         "(/%s, %d characters) within ROS's %d" % (
                             shown, len(ns) + 1, TOPIC_MAX_LENGTH - 1 - longest,
                             max(_NAMES, key=len), longest + 1, TOPIC_MAX_LENGTH))
    return '/' + ns if ns else ''


def frame_for(namespace, frame_id=None):
    """Return the frame of the twin in ``namespace``: ``frame_id``, or the node's default."""
    return frame_id or streams.default_frame_id(namespace_prefix(namespace) or '/',
                                                streams.NODE_NAME)


def topics(namespace):
    """Return {key: full topic name} of what the layouts show."""
    ns = namespace_prefix(namespace)
    found = {name: '%s/%s' % (ns, name) for name in _NAMES}
    found['diagnostics'] = '/diagnostics'
    return found


# -- URDF ---------------------------------------------------------------------------------

def _limits(tool):
    """Return the joint limits: bounds of what the node can publish, from the parameters."""
    cy, motor, battery = tool.cylinder, tool.motor, tool.battery
    hydraulic_n = tool.electronics.sensor_range_pa * cy.ram_area_m2
    no_load_rad_s = battery.max_voltage_v / motor.back_emf_v_s_per_rad
    stall_nm = motor.torque_constant_n_m_per_a * battery.max_voltage_v / motor.resistance_ohm
    return {
        # the rest position sits a contact depth behind 0; the end stop a little past the
        # stroke (both far below a millimetre)
        'ram': {'lower': -1e-3, 'upper': cy.stroke_m + 1e-3,
                # the sensor's full scale on the ram, doubled for end-stop contact
                'effort': 2.0 * hydraulic_n,
                # far above any published speed (a free advance peaks near 0.4 m/s)
                'velocity': 2.0},
        'motor': {'effort': 2.0 * stall_nm, 'velocity': 2.0 * no_load_rad_s},
    }


def _inertial(parent, mass, ixx, iyy, izz, xyz='0 0 0'):
    inertial = ET.SubElement(parent, 'inertial')
    ET.SubElement(inertial, 'origin', xyz=xyz, rpy='0 0 0')
    ET.SubElement(inertial, 'mass', value='%.6g' % mass)
    ET.SubElement(inertial, 'inertia', ixx='%.6g' % ixx, ixy='0', ixz='0', iyy='%.6g' % iyy,
                  iyz='0', izz='%.6g' % izz)


def urdf(tool, frame):
    """Return the URDF text of the tool with its frames under ``frame``."""
    lim = _limits(tool)
    robot = ET.Element('robot', name=frame)
    robot.append(ET.Comment(
        ' crimp_twin (generated by crimp-twin layout): the tool body is link %s, the node '
        'frame_id; the ram on its prismatic joint ram (0 to the stroke, cylinder.stroke_m), '
        'the motor rotor on its continuous joint motor: the joints of joint_states. Limits '
        'bound what the node publishes; geometry is indicative (the twin is lumped); '
        'inertials: the ram and rotor from the tool file, the body a 3 kg box. ' % frame))
    body = ET.SubElement(robot, 'link', name=frame)
    visual = ET.SubElement(body, 'visual')
    ET.SubElement(visual, 'origin', xyz='-0.15 0 0', rpy='0 0 0')
    ET.SubElement(ET.SubElement(visual, 'geometry'), 'box', size='0.30 0.07 0.09')
    # a 3 kg tool body, 0.30 x 0.07 x 0.09 m (the M18 tool weighs about 6 kg with battery)
    m, a, b, c = 3.0, 0.30, 0.07, 0.09
    _inertial(body, m, m * (b * b + c * c) / 12, m * (a * a + c * c) / 12,
              m * (a * a + b * b) / 12, xyz='-0.15 0 0')
    cy = tool.cylinder
    r = cy.ram_diameter_m / 2.0
    ram = ET.SubElement(robot, 'link', name=frame + '/ram_link')
    visual = ET.SubElement(ram, 'visual')
    ET.SubElement(visual, 'origin', xyz='0.01 0 0', rpy='0 1.5708 0')
    ET.SubElement(ET.SubElement(visual, 'geometry'), 'cylinder', radius='%g' % r,
                  length='0.02')
    length = 0.06
    m = cy.ram_mass_kg
    _inertial(ram, m, m * r * r / 2, m * (3 * r * r + length * length) / 12,
              m * (3 * r * r + length * length) / 12)
    rotor = ET.SubElement(robot, 'link', name=frame + '/motor_link')
    visual = ET.SubElement(rotor, 'visual')
    ET.SubElement(visual, 'origin', xyz='0 0 0', rpy='0 1.5708 0')
    ET.SubElement(ET.SubElement(visual, 'geometry'), 'cylinder', radius='0.015',
                  length='0.04')
    j = tool.motor.inertia_kg_m2  # about the axis (x); a 0.2 kg rotor's across it
    _inertial(rotor, 0.2, j, j / 2 + 0.2 * 0.04 ** 2 / 12, j / 2 + 0.2 * 0.04 ** 2 / 12)
    for name, kind, xyz in (('ram', 'prismatic', '0 0 0'), ('motor', 'continuous', '-0.25 0 0')):
        joint = ET.SubElement(robot, 'joint', name=name, type=kind)
        ET.SubElement(joint, 'parent', link=frame)
        ET.SubElement(joint, 'child', link='%s/%s_link' % (frame, name))
        ET.SubElement(joint, 'origin', xyz=xyz, rpy='0 0 0')
        ET.SubElement(joint, 'axis', xyz='1 0 0')
        ET.SubElement(joint, 'limit', **{k: '%.6g' % v for k, v in lim[name].items()})
    ET.indent(robot, space='  ')
    return '<?xml version="1.0"?>\n' + ET.tostring(robot, encoding='unicode') + '\n'


# -- Foxglove -----------------------------------------------------------------------------

GAUGE_SCRIPT = """\
// crimp_twin: the three FluidPressure topics (absolute Pa) as gauge bar, the unit of the
// paper's figures. Generated by crimp-twin layout.
export const inputs = %(inputs)s;
export const output = "%(output)s";
const ATM_PA = %(atm)r;
const latest: { [key: string]: number } = { pump: NaN, cylinder: NaN, sensor: NaN };
type Output = { header: unknown; pump: number; cylinder: number; sensor: number };
export default function script(event: {
  topic: string;
  message: { header: unknown; fluid_pressure: number };
}): Output {
  const key = event.topic.endsWith("/pump_pressure") ? "pump"
    : event.topic.endsWith("/cylinder_pressure") ? "cylinder" : "sensor";
  latest[key] = (event.message.fluid_pressure - ATM_PA) / 1e5;
  return { header: event.message.header, pump: latest.pump, cylinder: latest.cylinder,
           sensor: latest.sensor };
}
"""


def _plot(title, paths):
    return {'title': title,
            'paths': [{'value': p, 'enabled': True, 'timestampMethod': 'headerStamp'}
                      for p in paths],
            'showXAxisLabels': True, 'showYAxisLabels': True, 'showLegend': True,
            'legendDisplay': 'floating', 'isSynced': True, 'xAxisVal': 'timestamp',
            'sidebarDimension': 240}


def foxglove(tool, namespace, frame=None):
    """Return the Foxglove layout (a dict) for the twin in ``namespace``."""
    t = topics(namespace)
    frame = frame_for(namespace, frame)
    gauge = '%s%s/gauge_bar' % (FOXGLOVE_SCRIPT_PREFIX, frame)
    script = GAUGE_SCRIPT % {'inputs': json.dumps([t[p] for p in PRESSURES]),
                             'output': gauge, 'atm': tool.fluid.atmospheric_pressure_pa}
    urdf_layer = {'layerId': 'foxglove.Urdf', 'instanceId': 'crimp-twin-urdf',
                  'label': 'crimp_twin %s' % frame, 'visible': True, 'order': 1,
                  'sourceType': 'topic', 'topic': t['robot_description'], 'url': '',
                  'filePath': '', 'parameter': '', 'framePrefix': '',
                  'displayMode': 'auto', 'fallbackColor': '#ffffff'}
    config = {
        'Plot!pressures': _plot('Pressures (gauge bar)', ['%s.%s' % (gauge, k) for k in
                                                          ('pump', 'cylinder', 'sensor')]),
        'Plot!ram': _plot('Ram position (m)', ['%s.position[0]' % t['ram']]),
        'Plot!current': _plot('Motor current (A) and battery voltage (V)',
                              ['%s.data' % t['motor_current_stamped'],
                               '%s.voltage' % t['battery']]),
        'Plot!energy': _plot('Energy drawn (J)', ['%s.data' % t['energy_stamped']]),
        'StateTransitions!state': {'paths': [{'value': '%s.data' % t['tool_state'],
                                              'timestampMethod': 'receiveTime'}],
                                   'isSynced': True},
        'RawMessages!state': {'topicPath': '%s.data' % t['tool_state'], 'diffEnabled': False,
                              'diffMethod': 'custom', 'diffTopicPath': '',
                              'showFullMessageForDiff': False, 'expansion': 'all'},
        'DiagnosticSummary!diag': {'minLevel': 0, 'pinnedIds': [], 'hardwareIdFilter': '',
                                   'topicToRender': t['diagnostics'], 'sortByLevel': True},
        '3D!tool': {'followMode': 'follow-pose', 'followTf': frame,
                    'scene': {}, 'transforms': {}, 'topics': {},
                    'layers': {'crimp-twin-urdf': urdf_layer},
                    'cameraState': {'distance': 0.8, 'perspective': True, 'phi': 60,
                                    'thetaOffset': 45, 'target': [0, 0, 0],
                                    'targetOffset': [-0.1, 0, 0],
                                    'targetOrientation': [0, 0, 0, 1], 'fovy': 45,
                                    'near': 0.01, 'far': 100}},
    }
    layout = {'direction': 'row',
              'first': {'direction': 'column', 'first': 'Plot!pressures',
                        'second': 'Plot!ram', 'splitPercentage': 50},
              'second': {'direction': 'column',
                         'first': {'direction': 'row',
                                   'first': {'direction': 'column', 'first': 'Plot!current',
                                             'second': 'Plot!energy'},
                                   'second': '3D!tool'},
                         'second': {'direction': 'row', 'first': 'StateTransitions!state',
                                    'second': {'direction': 'column',
                                               'first': 'RawMessages!state',
                                               'second': 'DiagnosticSummary!diag'}},
                         'splitPercentage': 65}}
    return {'configById': config, 'globalVariables': {},
            'userNodes': {'crimp-twin-gauge-bar': {'name': 'crimp_twin gauge bar %s' % frame,
                                                   'sourceCode': script}},
            'playbackConfig': {'speed': 1}, 'layout': layout}


# -- PlotJuggler --------------------------------------------------------------------------

def plotjuggler(tool, namespace):
    """Return the PlotJuggler layout (XML text) for the twin in ``namespace``."""
    t = topics(namespace)
    atm = tool.fluid.atmospheric_pressure_pa
    root = ET.Element('root')
    root.append(ET.Comment(
        ' crimp_twin (generated by crimp-twin layout): live through the %s streamer (or a '
        'bag); pressures in gauge bar (custom series of the absolute Pa), ram, current and '
        'voltage, energy. Curve names are TOPIC/FIELD as its ROS 2 parser names them, '
        'JointState arrays by joint name. ' % PLOTJUGGLER_STREAMER))
    tabs = ET.SubElement(root, 'tabbed_widget', name='Main Window', parent='main_window')
    tab = ET.SubElement(tabs, 'Tab', tab_name='crimp_twin', containers='1')
    areas = [('pressures (gauge bar)', ['%s/gauge_bar' % t[p] for p in PRESSURES]),
             ('ram (m)', ['%s/ram/position' % t['ram']]),
             ('current (A) and voltage (V)', ['%s/data' % t['motor_current_stamped'],
                                              '%s/voltage' % t['battery']]),
             ('energy (J)', ['%s/data' % t['energy_stamped']])]
    splitter = ET.SubElement(ET.SubElement(tab, 'Container'), 'DockSplitter', orientation='-',
                             count=str(len(areas)),
                             sizes=';'.join(['%g' % (1.0 / len(areas))] * len(areas)))
    colors = ('#1f77b4', '#d62728', '#2ca02c', '#9467bd', '#ff7f0e', '#17becf', '#8c564b')
    k = 0
    for name, curves in areas:
        plot = ET.SubElement(ET.SubElement(splitter, 'DockArea', name=name), 'plot',
                             mode='TimeSeries', style='Lines', flip_x='false', flip_y='false')
        ET.SubElement(plot, 'range', left='0', right='1', top='1', bottom='0')
        ET.SubElement(plot, 'limitY')
        for curve in curves:
            ET.SubElement(plot, 'curve', name=curve, color=colors[k % len(colors)])
            k += 1
    ET.SubElement(tabs, 'currentTabIndex', index='0')
    ET.SubElement(root, 'use_relative_time_offset', enabled='1')
    plugins = ET.SubElement(root, 'Plugins')
    sub = ET.SubElement(plugins, 'plugin', ID=PLOTJUGGLER_STREAMER)
    for key, value in (('use_header_stamp', 'true'), ('discard_large_arrays', 'true'),
                       ('max_array_size', '100'), ('boolean_strings_to_number', 'true'),
                       ('remove_suffix_from_strings', 'true')):
        ET.SubElement(sub, key, value=value)
    selected = [t[p] for p in PRESSURES] + [t['ram'], t['motor_current_stamped'],
                                            t['battery'], t['energy_stamped'],
                                            t['tool_state']]
    ET.SubElement(sub, 'selected_topics', value=';'.join(selected))
    ET.SubElement(root, 'previouslyLoaded_Streamer', name=PLOTJUGGLER_STREAMER)
    maths = ET.SubElement(root, 'customMathEquations')
    for p in PRESSURES:
        snippet = ET.SubElement(maths, 'snippet', name='%s/gauge_bar' % t[p])
        ET.SubElement(snippet, 'global').text = ''
        ET.SubElement(snippet, 'function').text = 'return (value - %r) / 1e5' % atm
        ET.SubElement(snippet, 'linked_source').text = '%s/fluid_pressure' % t[p]
        ET.SubElement(snippet, 'additional_sources')
    ET.SubElement(root, 'snippets')
    ET.indent(root, space=' ')
    return "<?xml version='1.0' encoding='UTF-8'?>\n" + ET.tostring(root, encoding='unicode') \
        + '\n'


def render(tool, namespace, frame=None):
    """Return {file name: text} of the three views for the twin in ``namespace``."""
    frame = frame_for(namespace, frame)
    return {URDF: urdf(tool, frame),
            FOXGLOVE: json.dumps(foxglove(tool, namespace, frame), indent=2) + '\n',
            PLOTJUGGLER: plotjuggler(tool, namespace)}


def write(folder, files, opener):
    """Write ``files`` ({name: text}) into ``folder`` with ``opener(path)`` (atomic)."""
    paths = []
    for name, text in files.items():
        path = os.path.join(folder, name)
        with opener(path) as fh:
            fh.write(text)
        paths.append(path)
    return paths
