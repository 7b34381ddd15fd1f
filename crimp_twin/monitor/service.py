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
The monitor built from its settings and reset by its service, offline and live alike.

``build_monitor(args)`` reads the baseline parameter file and runs the reference crimp
(the settings of ``cli/monitor.py``'s ``add_monitor_arguments``); ``service_reset`` is
``~/reset_baseline`` of the live node.  Bad settings are a ``UsageError`` naming the option.
"""

import dataclasses
import math

from .core import Monitor
from .diagnosis import diagnoser_for
from .estimator import WEAR
from ..config import check_connector, check_voltage, clip, load_pack, load_tool
from ..files import UsageError
from ..model.params import ParamError

BASELINE_LABEL = 'packaged M18 parameters'   # the baseline when no file is named


def wear_parameters(args):
    """Return the tracked parameters with --wear-sigma and --band applied."""
    params = {p.label: p for p in WEAR}
    for option, pairs in (('--wear-sigma', args.wear_sigma), ('--band', args.band)):
        for label, text in pairs:
            if label not in params:
                raise UsageError('%s %s=%s: unknown parameter (parameters: %s)'
                                 % (option, label, text, ', '.join(params)))
            try:
                value = float(text)
            except ValueError:
                value = math.nan
            if not math.isfinite(value) or value <= 0.0:
                raise UsageError('%s %s=%s: expected a number > 0' % (option, label, text))
            p = params[label]
            params[label] = (dataclasses.replace(p, level_sigma=value)
                             if option == '--wear-sigma'
                             else dataclasses.replace(p, band=(p.band[0], value)))
    return tuple(params.values())


def attach_diagnoser(monitor, pack=None):
    """Give ``monitor`` its Diagnoser (``diagnoser_for``) and return it; UsageError if none."""
    try:
        monitor.diagnoser = diagnoser_for(monitor, pack)
    except (ParamError, OSError, ValueError) as exc:
        raise UsageError('--diagnose: %s' % str(exc).splitlines()[0]) from None
    return monitor


def build_monitor(args, baseline=None, *, diagnose=None):
    """
    Load the baseline and run the reference crimp; UsageError on bad input.

    ``baseline`` (a parameter file) replaces ``--baseline``: the live service reset.
    ``diagnose`` (default ``args.diagnose``, where the verb has it): with its Diagnoser,
    the full model's curves of each cause run too (``attach_diagnoser``).
    """
    baseline = args.baseline if baseline is None else (baseline or None)
    params = wear_parameters(args)
    tool = load_tool(baseline, args.set)
    check_connector(tool, args.connector)
    check_voltage(tool, args.reference_voltage, '--reference-voltage')
    share = None
    if getattr(args, 'pack', None):
        try:
            share = load_pack(args.pack).lumped_share_ohm()
        except (ParamError, OSError, ValueError) as exc:
            raise UsageError('--pack %s: %s' % (args.pack, str(exc).splitlines()[0])) from None
    try:
        monitor = Monitor(tool, args.connector, voltage_v=args.reference_voltage,
                          params=params, baseline_label=baseline or BASELINE_LABEL,
                          pack_share_ohm=share, terminal=share is not None)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    if getattr(args, 'diagnose', False) if diagnose is None else diagnose:
        attach_diagnoser(monitor, getattr(args, 'pack', None))
    return monitor


def service_reset(monitor, reload=None, baseline=None):
    """
    Return (the monitor to follow the tool with, success, message): the service reset.

    With ``reload`` (``baseline`` -> a new Monitor, e.g. ``build_monitor``'s) the baseline
    is read again from the parameter file ``baseline`` ('' or None: the packaged file) and
    the wear state starts cleared against it; a file that does not load keeps ``monitor``,
    its baseline and its wear state.  Without ``reload`` the wear state of ``monitor`` is
    cleared at its own baseline.
    """
    if reload is not None:
        try:
            monitor = reload(baseline)
        except (UsageError, ParamError, OSError) as exc:
            return monitor, False, ('baseline %s not loaded, the baseline and the wear state '
                                    'kept: %s' % (baseline or BASELINE_LABEL, clip(exc, 300)))
    else:
        monitor.reset_baseline()
    return monitor, True, 'wear state reset to the baseline (%s): cleared' % (
        monitor.baseline_label)
