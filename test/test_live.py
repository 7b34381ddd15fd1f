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
``validate --live``: the node, in real time in-process over DDS, fed a recording's inputs.

The sim node runs in this process (test/conftest.py keeps DDS on this host, on a domain
of its own) at real-time factor 1, publishing every model sample (1 kHz) so that the
pump-stroke ripple of the motor current is resolved as the offline twin resolves it.
The recording is the synthetic reference, regenerated with the current model.  The run
takes as long as the recording, about 13 s.  Nothing here asserts a timing figure.

This is the one test of the node against the wall clock, so its assertions hold on a
loaded machine: a starved process misses ticks (gaps in the node's streams, which
``validate`` leaves uncompared), lags, runs its callbacks late and jumps ahead, and the
pump-ripple of the motor current is then compared at shifted samples.  The limits on
the slow signals are therefore the validate limits widened by what the node reports of
its own real-time behaviour: the model time it jumped over, its largest lag and its
largest callback lateness (an input is applied when its callback runs), each times the
fastest the signal moves in the recording.  On an idle machine those are a few ms and
the limits are validate's.  Exact agreement of node and offline model is asserted where
the test owns the clock (test_node.py::test_stepped_by_clock_the_node_crimps_exactly_as_offline).
"""

import json
import math

from crimp_twin.bag.reader import read_bag
from crimp_twin.cli import validate
from crimp_twin.node.sim_node import running
import numpy as np
import pytest
from rclpy.parameter import Parameter

NAMESPACE = '/live'


@pytest.fixture(scope='module')
def reference(references):
    """Return the fresh MCAP reference bag, made once per session in conftest."""
    return references[0]


@pytest.fixture(scope='module')
def sim():
    # the synthetic reference is the ideal source's crimp (scripts/make_reference_bag.py):
    # the node reads its battery_voltage the same way (the paper's reading)
    with running(namespace=NAMESPACE, parameter_overrides=[
            Parameter('battery_source', value='ideal'),
            Parameter('publish_rate_hz', value=1000.0)]) as node:
        yield node


def test_live_node_fed_the_reference_stays_within_thresholds(sim, reference, tmp_path, capsys):
    rc = validate.main(['--live', reference, '--namespace', NAMESPACE, '--out', str(tmp_path)])
    out, err = capsys.readouterr()
    assert rc in (0, 1), out + err  # 1: a limit exceeded (the current's ripple, under load)
    assert 'live node `/live/crimp_twin` over DDS' in out
    with open(str(tmp_path / 'validate.json'), encoding='utf-8') as fh:
        doc = json.load(fh)
    assert doc['synthetic']
    signals = {s['name']: s for s in doc['signals']}
    assert set(signals) == {'ram_position', 'cylinder_pressure', 'motor_current', 'energy'}
    # slow signals: within the validate limits (5 %, 8 %), widened by the time shift the
    # node reports (none on an idle machine) times the recording's fastest rate of change
    total = sim.stats.total
    shift_s = total.skipped_s + total.lag_max_s + total.lateness_max_s
    rec = read_bag(reference, required=['ram', 'motor_current', 'battery_voltage'])
    ram = rec.series['ram']
    ram_speed = float(np.nanmax(np.abs(np.diff(ram.columns['position']))
                                / np.maximum(np.diff(ram.t_ns) * 1e-9, 1e-6)))
    # the energy is the integral of voltage x current (the recording has no energy topic)
    power = float(np.max(np.abs(rec.series['motor_current'].columns['value']))
                  * np.max(rec.series['battery_voltage'].columns['value']))
    for name, limit_pct, rate in (('ram_position', 5.0, ram_speed), ('energy', 8.0, power)):
        sig = signals[name]
        allowed = limit_pct / 100.0 * sig['full_scale'] + rate * shift_s
        assert math.isfinite(allowed) and sig['max_error'] <= allowed, (
            name, sig['max_error'], allowed, shift_s)
    # the node crimped once, from rest, as the recording did, and was left released; its
    # crimp time is the model's, a lagging node latches it late by at most its backlog
    assert len(sim.crimps) == 1
    assert sim.crimps[0].crimp_time_s == pytest.approx(
        doc['cutoff_time_s'], abs=0.02 + sim.stats.total.backlog_max_s)
    assert sim.outputs['trigger'] is False and sim.outputs['retract'] is False


def test_no_node_is_one_line_and_exit_2(reference, capsys):
    rc = validate.main(['--live', reference, '--namespace', '/nobody', '--live-timeout', '1'])
    out, err = capsys.readouterr()
    assert rc == 2
    assert 'no sim node answered on /nobody/tool_state within 1 s' in err
    assert len(err.strip().splitlines()) == 1 and 'Traceback' not in err


def test_set_is_refused_with_live(reference, capsys):
    rc = validate.main(['--live', reference, '--set', 'gear.ratio=11.646'])
    assert rc == 2
    assert '--set changes the offline model' in capsys.readouterr().err
