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
A recording's topics, joints and units mapped to the node's: --map, --joint, --unit, --map-file.

The monitor (offline and live), validate and calibrate read a tool's recording through the
same mapping, and convert its values to the node's units (absolute Pa, m) by ``to_si``.
"""

from .topics import READ_KEYS
from ..config import read_yaml
from ..files import UsageError

# recorded unit -> (scale to Pa, gauge: add the atmosphere)
PRESSURE_UNITS = {'pa': (1.0, False), 'pa_gauge': (1.0, True), 'bar': (1e5, False),
                  'bar_gauge': (1e5, True)}
LENGTH_UNITS = {'m': 1.0, 'mm': 1e-3}
PRESSURE_KEYS = ('pump_pressure', 'cylinder_pressure', 'pressure_sensor')


def topic_names(pairs):
    names = {}
    for key, topic in pairs:
        if key not in READ_KEYS:
            raise UsageError('--map %s=%s: unknown topic key %r (keys: %s)' % (
                key, topic, key, ', '.join(READ_KEYS)))
        names[key] = topic if topic.startswith('/') else '/' + topic
    return names


def mappings(args):
    """Return (topics, joints, units) from --map-file, then --map, --joint and --unit."""
    doc = {}
    if args.map_file:
        doc = read_yaml(args.map_file) or {}
        unknown = sorted(set(doc) - {'topics', 'joints', 'units'}) if isinstance(doc, dict) \
            else ['(not a mapping)']
        if unknown:
            raise UsageError('%s: unknown section(s) %s (expected topics, joints, units)'
                             % (args.map_file, ', '.join(unknown)))
    merged = []
    for section, pairs in (('topics', args.map), ('joints', args.joint), ('units', args.unit)):
        table = doc.get(section) or {}
        if not isinstance(table, dict):
            raise UsageError('%s: %s: expected KEY: value pairs' % (args.map_file, section))
        table = {str(k): str(v) for k, v in table.items()}
        table.update(dict(pairs))
        merged.append(table)
    topics, joints, units = merged
    for key, unit in units.items():
        allowed = (PRESSURE_UNITS if key in PRESSURE_KEYS
                   else LENGTH_UNITS if key == 'ram' else None)
        if allowed is None or unit not in allowed:
            raise UsageError('--unit %s=%s: %s' % (
                key, unit, 'units are for %s and ram' % ', '.join(PRESSURE_KEYS)
                if allowed is None else 'expected one of %s' % ', '.join(allowed)))
    return topic_names(topics.items()), joints, units


def to_si(rec, units, atmospheric_pa):
    """Convert the recorded series given in other units to the node's (absolute Pa, m)."""
    for key, unit in units.items():
        series = rec.series.get(key)
        if series is None:
            continue
        if key == 'ram':
            for col in ('position', 'velocity'):
                series.columns[col] = series.columns[col] * LENGTH_UNITS[unit]
        else:
            scale, gauge = PRESSURE_UNITS[unit]
            series.columns['value'] = (series.columns['value'] * scale
                                       + (atmospheric_pa if gauge else 0.0))
