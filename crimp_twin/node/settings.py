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
Node parameters: names, descriptions and checks, free of ROS.

The node declares what is listed here and runs every value through these checks, at
start (a failure is one line and exit status 2) and on ``ros2 param set`` (a failure
is the reason of an unsuccessful SetParametersResult).
"""

import dataclasses
import math

from ..bag.storage import DEFAULT_STORAGE, STORAGES  # noqa: F401  (the node's default)
from ..config import DEFAULT_CONNECTOR, DEFAULT_PACK, load_pack  # noqa: F401  (the node's)
from ..model.params import ParamError, voltage_problem
from ..twin.core import BATTERY_SOURCES, contact_position_m, IDEAL, PACK

DEFAULT_PUBLISH_RATE_HZ = 100.0
DEFAULT_REAL_TIME_FACTOR = 1.0
DEFAULT_MAX_LAG_S = 0.1

# A timer faster than the 1 kHz electronics sample clock would tick without a sample to
# run; slower than 1 Hz the streams are no longer a live view.
RATE_RANGE_HZ = (1.0, 1000.0)
# Above ~40 the model cannot keep up on one core (bench/node_bench.py).
RTF_MAX = 100.0
MAX_LAG_MAX_S = 10.0
# What the stamp arithmetic carries: a published sample lies up to max_lag_s plus one
# sample of model time from the clock's anchor, i.e. (max_lag_s + 1 ms) / rtf of clock
# time, which must stay a ROS stamp (int64 nanoseconds: until the year 2262, some 7e9 s
# from now).  At 1e-6 that is 1e7 s (four months): a margin of 700 on the int64 range.
# Slower than a millionth of real time a crimp would take some 300 years of clock.
RTF_MIN = 1e-6
# REP 2003: a driver offers reliable streams (SystemDefaultsQoS) and the consumer chooses;
# best_effort is the sensor-data profile, for consumers that want it on a lossy link.
RELIABILITIES = ('reliable', 'best_effort')
DEFAULT_RELIABILITY = 'reliable'


@dataclasses.dataclass(frozen=True)
class Spec:
    """One node parameter: its name, what it means and whether it may change at runtime."""

    name: str
    description: str
    read_only: bool


SPECS = (
    Spec('params_file', 'tool parameter file (YAML); default: the packaged M18 file', True),
    Spec('connector', 'application load by name, a key of connectors: in the params file',
         True),
    Spec('initial_voltage_v', 'battery voltage until a battery_voltage message arrives [V]',
         True),
    Spec('cutoff_pressure_bar', 'motor cutoff set point, gauge [bar]; default: the params '
         'file; at runtime, not while recording a bag', False),
    Spec('publish_rate_hz', 'timer rate: model advance and stream publication [Hz]', False),
    Spec('real_time_factor', 'model seconds per clock second; ignored under use_sim_time',
         False),
    Spec('max_lag_s', 'largest backlog of model time [s] before the model jumps ahead',
         False),
    Spec('record_bag', 'record inputs and outputs into this new rosbag2 folder; empty: off',
         True),
    Spec('record_storage', 'storage of record_bag: mcap or sqlite3', True),
    Spec('record_diagnostics', 'also record /diagnostics into record_bag (as ros2 bag record '
         '-a would)', True),
    Spec('frame_id', 'header frame of the stamped outputs, live and in record_bag; default: '
         'the namespace (without slashes), or the node name in the root namespace', True),
    Spec('qos_reliability', 'reliability of the output streams: reliable (REP 2003 '
         'default) or best_effort (sensor-data profile)', True),
    # the battery (docs/pack.md, docs/node.md): the pack in the loop, or the voltage topic
    Spec('battery_source', 'pack: the node steps battery_pack, whose terminal voltage '
         'drives the motor (battery_voltage messages are then not applied); topic: the '
         'battery_voltage topic is the terminal voltage of battery_pack at the tool (its '
         "resistance not applied again); ideal: the topic's voltage as the ideal source "
         "behind the lumped resistance (Eq. 5, the paper's reading)", True),
    Spec('battery_pack', 'pack of battery_source pack (stepped, in its file state) or '
         'topic (whose resistance the recorded voltage holds): cp2.0, xc5.0 or a pack file',
         True),
    Spec('faults_enabled', 'serve ~/inject_fault (docs/faults.md); false: every call is '
         'refused, as a tool in service', True),
    # the heat with the pack in the loop (twin/heat.py) and ~/swap_battery's pack
    Spec('ambient_temperature_c', 'battery_source pack: the room the tool and its pack '
         'start in and cool to [degC]', True),
    Spec('swap_battery_soc', 'state of charge of the pack ~/swap_battery puts in [1]', False),
    Spec('swap_battery_temperature_c', 'temperature of the pack ~/swap_battery puts in '
         '[degC], within the cell data', False),
)
SWAP_SOC_DEFAULT = 1.0
DEFAULT_AMBIENT_C = 25.0
DEFAULT_BATTERY_SOURCE = PACK  # BATTERY_SOURCES: the twin's (twin.core.make_stepper)
DEFAULT_BATTERY_PACK = DEFAULT_PACK
PACING = ('publish_rate_hz', 'real_time_factor', 'max_lag_s')  # check_pacing's arguments


def limits(tool, connector=None):
    """
    Return {name: (low, high)} of the numeric parameters, for the descriptors' ranges.

    The ranges are closed; the checks below also refuse an open end (a lag of 0) and the
    relation between the pacing settings.  With ``connector``, the cutoff's range starts
    at its floor (``cutoff_floor_pa``), else at 0.
    """
    return {
        'initial_voltage_v': (0.0, tool.battery.max_voltage_v),
        'cutoff_pressure_bar': (0.0 if connector is None else
                                cutoff_floor_pa(tool, connector) / 1e5,
                                tool.electronics.sensor_range_pa / 1e5),
        'publish_rate_hz': RATE_RANGE_HZ,
        'real_time_factor': (RTF_MIN, RTF_MAX),
        'max_lag_s': (0.0, MAX_LAG_MAX_S),
        'ambient_temperature_c': (-40.0, 80.0),
        'swap_battery_soc': (0.0, 1.0),
        'swap_battery_temperature_c': (-40.0, 80.0),
    }


CONSTRAINTS = {
    'cutoff_pressure_bar': '>= the floor of the connector: the return spring at the die '
                           'contact over the ram area',
    'real_time_factor': '>= %g (stamps stay int64 nanoseconds)' % RTF_MIN,
    'max_lag_s': '>= 2 * real_time_factor / publish_rate_hz',
    'connector': 'a key of connectors: in params_file',
    'record_storage': ' or '.join(STORAGES),
    'qos_reliability': ' or '.join(RELIABILITIES),
    'battery_source': ' or '.join(BATTERY_SOURCES),
}


def _where(name):
    return 'parameter %r' % name


def number(name, value, low, high, *, low_open=False):
    """Return ``value`` as a float in [low, high] (or (low, high]); ParamError otherwise."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParamError('%s: expected a number, got %r' % (_where(name), value))
    value = float(value)
    inside = (low < value if low_open else low <= value) and value <= high
    if not (math.isfinite(value) and inside):
        raise ParamError('%s: must be a number in %s%g, %g], got %r'
                         % (_where(name), '(' if low_open else '[', low, high, value))
    return value


def text(name, value):
    """Return ``value`` if it is a string; ParamError otherwise."""
    if not isinstance(value, str):
        raise ParamError('%s: expected a string, got %r' % (_where(name), value))
    return value


@dataclasses.dataclass(frozen=True)
class Pacing:
    """The runtime-changeable settings of the real-time loop."""

    publish_rate_hz: float
    real_time_factor: float
    max_lag_s: float

    @property
    def period_s(self):
        return 1.0 / self.publish_rate_hz


def check_pacing(publish_rate_hz, real_time_factor, max_lag_s):
    """
    Check the pacing settings alone and together; return a Pacing.

    The lag bound must leave room for two ticks of model time, else an ordinary tick
    (one period behind) or a slightly late one would make the model jump ahead.
    """
    rate = number('publish_rate_hz', publish_rate_hz, *RATE_RANGE_HZ)
    rtf = number('real_time_factor', real_time_factor, RTF_MIN, RTF_MAX)
    lag = number('max_lag_s', max_lag_s, 0.0, MAX_LAG_MAX_S, low_open=True)
    need = 2.0 * rtf / rate
    if lag < need:
        raise ParamError('%s: must be at least two ticks of model time, 2 * real_time_factor'
                         ' / publish_rate_hz = %g s, got %g' % (_where('max_lag_s'), need, lag))
    return Pacing(rate, rtf, lag)


def check_connector(tool, value):
    """Return the connector name if ``tool`` has it."""
    name = text('connector', value)
    if name not in tool.connectors:
        raise ParamError('%s: unknown connector %r (known: %s)'
                         % (_where('connector'), name, ', '.join(sorted(tool.connectors))))
    return name


def check_voltage(tool, value):
    """Return the initial battery voltage [V], within 0 and the pack's maximum."""
    return number('initial_voltage_v', value, 0.0, tool.battery.max_voltage_v)


def cutoff_floor_pa(tool, connector):
    """
    Return the lowest cutoff set point that can close the die on ``connector`` [Pa, gauge].

    The physical floor: the return spring's force with the die at the connector, over
    the ram's area; a cutoff below it stops the motor before the die touches the
    connector, whatever the friction (which only adds to the pressure needed).  And at
    least one step of the pressure sensor's converter, the smallest reading the
    electronics can compare.  For the packaged tool and the 750 MCM splice, 1.86 bar.
    """
    cyl = tool.cylinder
    spring_n = cyl.spring_rate_n_per_m * (cyl.spring_preload_m
                                          + contact_position_m(tool, connector))
    return max(spring_n / cyl.ram_area_m2, tool.electronics.sensor_resolution_pa)


def check_cutoff_bar(tool, value, connector=None):
    """
    Return the cutoff set point in Pa (gauge), within the sensor range.

    With ``connector``, also above the cutoff floor for it (``cutoff_floor_pa``).
    """
    high = tool.electronics.sensor_range_pa / 1e5
    if connector is None:
        return 1e5 * number('cutoff_pressure_bar', value, 0.0, high, low_open=True)
    floor = cutoff_floor_pa(tool, connector)
    bar = number('cutoff_pressure_bar', value, floor / 1e5, high)
    return 1e5 * bar


def check_cutoff_pa(tool, value, connector, name='cutoff_pressure_pa'):
    """Return a cutoff set point given in Pa (a goal's field): the checks, the words in Pa."""
    floor = cutoff_floor_pa(tool, connector)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParamError('%s: expected a number, got %r' % (name, value))
    value = float(value)
    if not (math.isfinite(value) and floor <= value <= tool.electronics.sensor_range_pa):
        raise ParamError('%s: must be a number in [%.6g, %.6g] Pa (from the pressure that '
                         'brings the die to the connector against the return spring to the '
                         'sensor range), got %r Pa'
                         % (name, floor, tool.electronics.sensor_range_pa, value))
    return value


# A lithium-ion cell is full at 4.2 V and discharged at 2.5 V, where a pack's electronics
# switch it off (the cell makers' discharge cut-off); a pack of max_voltage_v / 4.2 cells in
# series delivers nothing below that many times 2.5 V.
CELL_FULL_V = 4.2
CELL_CUTOFF_V = 2.5


def min_pack_voltage_v(tool):
    """Return the lowest voltage the pack delivers [V]: its cells at their discharge cut-off."""
    cells = max(1, round(tool.battery.max_voltage_v / CELL_FULL_V))
    return cells * CELL_CUTOFF_V


def goal_voltage_problem(tool, value):
    """Return why a goal's voltage set point cannot run, or None (the pack's range)."""
    problem = voltage_problem(tool, value)
    if problem is None and value < min_pack_voltage_v(tool):
        return ('below the pack minimum %g V (%d cells at their %g V discharge cut-off), '
                'got %r V' % (min_pack_voltage_v(tool), min_pack_voltage_v(tool) / CELL_CUTOFF_V,
                              CELL_CUTOFF_V, value))
    return problem


def choice(name, value, choices):
    """Return the string ``value`` if it is one of ``choices``; ParamError otherwise."""
    word = text(name, value)
    if word not in choices:
        raise ParamError('%s: expected one of %s, got %r' % (_where(name), ', '.join(choices),
                                                             word))
    return word


def check_storage(value):
    """Return the bag storage name if it is one of STORAGES."""
    return choice('record_storage', value, STORAGES)


def check_reliability(value):
    """Return the stream reliability name if it is one of RELIABILITIES."""
    return choice('qos_reliability', value, RELIABILITIES)


def check_battery(source, pack):
    """
    Return (battery_source, model.pack.Pack or None), the pack loaded where it is used.

    With ``pack`` and ``topic`` the node needs battery_pack (stepped, or whose share of
    the lumped resistance the topic's terminal voltage holds); with ``ideal`` it is not read.
    """
    source = choice('battery_source', source, BATTERY_SOURCES)
    name = text('battery_pack', pack)
    if source == IDEAL:
        return source, None
    try:
        return source, load_pack(name)
    except ParamError as exc:
        raise ParamError('%s: %s' % (_where('battery_pack'), exc)) from None
