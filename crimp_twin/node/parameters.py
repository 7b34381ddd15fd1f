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
The node's parameters: declaration with types and ranges, and checked changes at run time.

``Parameters`` owns the settings they give (the tool, connector, set points, pacing,
...); the ranges and checks themselves live in ``settings``.
"""

import contextlib
import copy
import sys

from rcl_interfaces.msg import (FloatingPointRange, ParameterDescriptor, ParameterType,
                                SetParametersResult)
from rclpy.exceptions import InvalidParameterValueException
from rclpy.parameter import Parameter

from . import settings
from .. import streams
from ..config import default_params_file, load_tool, read_yaml
from ..model.params import ParamError

DOUBLE = ParameterType.PARAMETER_DOUBLE
TYPE_WORDS = {Parameter.Type.DOUBLE: 'number', Parameter.Type.STRING: 'string',
              Parameter.Type.BOOL: 'boolean', Parameter.Type.INTEGER: 'integer'}
# The node's constructor options (SimNode, ManagedSimNode): every override (-p, a params
# file) becomes a declared parameter, so that _declare reads it (and coerces it) and the
# ones left over are the misspelt names, through rclpy's public parameter API alone.
NODE_OPTIONS = {'automatically_declare_parameters_from_overrides': True}


@contextlib.contextmanager
def override_errors():
    """
    Turn rclpy's refusal of an override without a value into one line (ParamError).

    rcl reads ``-p NAME:=[]`` (or an empty list in a params file) as a parameter of no
    type, which rclpy cannot declare from the overrides (NODE_OPTIONS): it raises inside
    the node's constructor, before the twin's own checks, and names no parameter; no
    public rclpy call lists the overrides that would name it.
    """
    try:
        yield
    except ValueError as exc:
        if 'PARAMETER_NOT_SET' not in str(exc):
            raise
        raise ParamError('a parameter override has no value (NAME:=[] on the command line, '
                         'or an empty list in the params file), which rclpy cannot declare '
                         'and does not name: give every override a value') from None


def ros_arguments(kwargs):
    """Return the command-line arguments rcl reads for a node made with ``kwargs``."""
    glob = list(sys.argv) if kwargs.get('use_global_arguments', True) else []
    return glob + list(kwargs.get('cli_args') or [])


def shared_file_keys(args):
    """
    Return the parameter names of the wildcard sections (``/**``) of ``--params-file`` files.

    Such a section is shared by every node of a launch, each taking its own keys: rclpy
    ignores the rest, and so does the twin (with a warning); a key in a section that names
    this node is the twin's alone, and one it does not know is refused as a typo.
    """
    keys = set()

    def names(params, prefix=''):
        for key, value in (params.items() if isinstance(params, dict) else ()):
            if isinstance(value, dict):
                names(value, prefix + str(key) + '.')
            else:
                keys.add(prefix + str(key))

    def sections(doc, path):
        for key, value in (doc.items() if isinstance(doc, dict) else ()):
            if key == 'ros__parameters':
                if '*' in path:
                    names(value)
            else:
                sections(value, path + '/' + str(key))

    for i, arg in enumerate(args[:-1]):
        if arg == '--params-file':
            try:
                sections(read_yaml(args[i + 1]), '')
            except ParamError:
                pass  # rcl read it already; what it says of it stands
    return keys


# What rclpy declares on every node itself (TimeSource, TypeDescriptionService), with its
# descriptors: an override of one is declared with a plain descriptor first, so it is
# declared again with rclpy's (test_node checks these against a plain rclpy Node).
RCLPY_PARAMETERS = {
    'start_type_description_service': ParameterDescriptor(
        name='start_type_description_service', type=ParameterType.PARAMETER_BOOL,
        description='If enabled, start the ~/get_type_description service.', read_only=True),
    'use_sim_time': ParameterDescriptor(name='use_sim_time',
                                        type=ParameterType.PARAMETER_BOOL),
}


class Parameters:
    """Declare, check and apply the node's parameters; hold the settings they give."""

    def __init__(self, node):
        self.node = node

    def declare(self):
        """Declare and check every parameter; refuse the ones not declared; load the tool."""
        node = self.node
        node.add_pre_set_parameters_callback(self._coerce_parameters)
        self._declare_rclpy_parameters()
        path = settings.text('params_file', self._declare('params_file', default_params_file()))
        try:
            self.tool = load_tool(path or None)
        except ParamError as exc:
            raise ParamError("parameter 'params_file': %s" % exc) from None
        tool = self.tool
        self.connector = settings.check_connector(
            tool, self._declare('connector', settings.DEFAULT_CONNECTOR))
        limits = settings.limits(tool, self.connector)
        self.initial_voltage_v = settings.check_voltage(
            tool, self._declare('initial_voltage_v', tool.battery.nominal_voltage_v, limits))
        self.cutoff_pressure_pa = settings.check_cutoff_bar(
            tool, self._declare('cutoff_pressure_bar',
                                tool.electronics.cutoff_pressure_pa / 1e5, limits),
            self.connector)
        self.pacing = settings.check_pacing(
            self._declare('publish_rate_hz', settings.DEFAULT_PUBLISH_RATE_HZ, limits),
            self._declare('real_time_factor', settings.DEFAULT_REAL_TIME_FACTOR, limits),
            self._declare('max_lag_s', settings.DEFAULT_MAX_LAG_S, limits))
        self.storage = settings.check_storage(
            self._declare('record_storage', settings.DEFAULT_STORAGE))
        self.bag_path = settings.text('record_bag', self._declare('record_bag', ''))
        self.record_diagnostics = bool(self._declare('record_diagnostics', True))
        self.faults_enabled = bool(self._declare('faults_enabled', False))
        self.reliability = settings.check_reliability(
            self._declare('qos_reliability', settings.DEFAULT_RELIABILITY))
        # the twin makes the physics of the source (twin.core.make_stepper); ``battery``
        # is the pack in the loop (battery_source pack), None otherwise
        self.battery_source, self.battery_pack = settings.check_battery(
            self._declare('battery_source', settings.DEFAULT_BATTERY_SOURCE),
            self._declare('battery_pack', settings.DEFAULT_BATTERY_PACK))
        self.battery = self.battery_pack if self.battery_source == 'pack' else None
        self.ambient_c = self._declare('ambient_temperature_c', settings.DEFAULT_AMBIENT_C,
                                       limits)
        self._declare('swap_battery_soc', settings.SWAP_SOC_DEFAULT, limits)
        self._declare('swap_battery_temperature_c', settings.DEFAULT_AMBIENT_C, limits)
        self.frame_id = settings.text('frame_id', self._declare(
            'frame_id', streams.default_frame_id(node.get_namespace(), node.get_name())))
        # a misspelt -p NAME:=VALUE (or file key) would otherwise be silently ignored: the
        # overrides rclpy declared (NODE_OPTIONS) that are neither ours nor rclpy's own
        declared = set(node.list_parameters([], 0).names)
        unknown = sorted(declared - {s.name for s in settings.SPECS} - set(RCLPY_PARAMETERS))
        shared = shared_file_keys(getattr(node, '_ros_arguments', []))
        self.ignored_parameters = [name for name in unknown if name in shared]
        for name in self.ignored_parameters:
            node.undeclare_parameter(name)
        if self.ignored_parameters:
            node.get_logger().warning(
                'ignored %s of a shared (/**) section of the parameter file: not parameters '
                'of this node (as rclpy ignores them)'
                % ', '.join(map(repr, self.ignored_parameters)))
        unknown = [name for name in unknown if name not in shared]
        if unknown:
            raise ParamError('unknown parameter%s %s (declared: %s)'
                             % ('s' if len(unknown) > 1 else '', ', '.join(map(repr, unknown)),
                                ', '.join(sorted(declared - set(unknown)))))
        node.add_on_set_parameters_callback(self._check_parameters)
        node.add_post_set_parameters_callback(self._apply_parameters_locked)

    def _declare(self, name, default, limits=None):
        """Declare a parameter of a fixed type (the default's), with its range if it has one."""
        spec = next(s for s in settings.SPECS if s.name == name)
        kind = Parameter.Type.from_parameter_value(default)
        descriptor = ParameterDescriptor(description=spec.description, type=kind.value,
                                         read_only=spec.read_only,
                                         additional_constraints=settings.CONSTRAINTS.get(
                                             name, ''))
        if limits and name in limits:
            low, high = limits[name]
            descriptor.floating_point_range = [FloatingPointRange(from_value=float(low),
                                                                  to_value=float(high))]
        value = given = self._take_override(name, default)
        if (kind == Parameter.Type.DOUBLE
                and Parameter.Type.from_parameter_value(given) == Parameter.Type.INTEGER):
            value = float(given)  # -p real_time_factor:=1 means the double 1.0
        if Parameter.Type.from_parameter_value(value) != kind:
            raise ParamError('parameter %r: expected a %s, got %r'
                             % (name, TYPE_WORDS[kind], given))
        try:  # declared with the override's value: rclpy checks the range
            return self.node.declare_parameter(name, value, descriptor, ignore_override=True).value
        except InvalidParameterValueException:
            low, high = limits[name]
            raise ParamError('parameter %r: must be a number in [%g, %g], got %r'
                             % (name, low, high, given)) from None

    def _take_override(self, name, default):
        """Return the override of ``name`` (declared by NODE_OPTIONS), undeclared; or default."""
        if not self.node.has_parameter(name):
            return default
        value = self.node.get_parameter(name).value
        self.node.undeclare_parameter(name)
        return value

    def _declare_rclpy_parameters(self):
        """Give an override of rclpy's own parameters rclpy's descriptor and type check."""
        node = self.node
        for name, descriptor in RCLPY_PARAMETERS.items():
            if not node.has_parameter(name) or node.describe_parameter(name) == descriptor:
                continue
            value = self._take_override(name, None)
            if Parameter.Type.from_parameter_value(value).value != descriptor.type:
                raise ParamError('parameter %r: expected a %s, got %r'
                                 % (name, TYPE_WORDS[Parameter.Type(descriptor.type)], value))
            node.declare_parameter(name, value, copy.deepcopy(descriptor), ignore_override=True)

    def _coerce_parameters(self, params):
        """``ros2 param set NODE real_time_factor 2`` sets the double 2.0, not an integer."""
        out = []
        for param in params:
            if (param.type_ == Parameter.Type.INTEGER and self.node.has_parameter(param.name)
                    and self.node.describe_parameter(param.name).type == DOUBLE):
                param = Parameter(param.name, Parameter.Type.DOUBLE, float(param.value))
            out.append(param)
        return out

    def _check_parameters(self, params):
        changes = {p.name: p.value for p in params}
        pacing = {name: changes.get(name, getattr(self.pacing, name))
                  for name in settings.PACING}
        try:
            settings.check_pacing(**pacing)
            if 'cutoff_pressure_bar' in changes:
                settings.check_cutoff_bar(self.tool, changes['cutoff_pressure_bar'],
                                          self.connector)
                recorder = self.node.recording.recorder
                if recorder is not None:
                    raise ParamError('parameter %r: not while recording to %s (its metadata '
                                     'holds the set point)'
                                     % ('cutoff_pressure_bar', recorder.path))
        except ParamError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    def _apply_parameters_locked(self, params):
        with self.node.lock:
            restart = self._apply_parameters(params)
        if restart:  # (the tick thread stops and starts without the model lock)
            self.node.ticking.retime()

    def _apply_parameters(self, params):
        """Apply the changes; return True if the ticking is to restart (rate, clock)."""
        names = {p.name for p in params}
        restart = False
        if 'cutoff_pressure_bar' in names:
            self.cutoff_pressure_pa = settings.check_cutoff_bar(
                self.tool, self.node.get_parameter('cutoff_pressure_bar').value, self.connector)
            twin = self.node.twin
            if twin is not None:  # else configure builds the twin with it
                twin.set_cutoff(self.cutoff_pressure_pa)
            self.node.get_logger().info('cutoff set point %.1f bar from the next sample on'
                                        % (self.cutoff_pressure_pa / 1e5))
        if names & set(settings.PACING):
            old = self.pacing
            self.pacing = settings.check_pacing(
                **{n: self.node.get_parameter(n).value for n in settings.PACING})
            restart = self.pacing.publish_rate_hz != old.publish_rate_hz
            twin = self.node.twin
            if self.pacing.real_time_factor != old.real_time_factor and twin is not None:
                twin.clock.rebase(self.node.ticking.clock_now_ns(), self.effective_rtf())
        if 'use_sim_time' in names:
            self.node.ticking.anchor_stale = True
            restart = True  # the executor's timer under use_sim_time, else the tick thread
        return restart

    def sim_time(self):
        """Return True under use_sim_time."""
        return bool(self.node.get_parameter('use_sim_time').value)

    def effective_rtf(self):
        """Return the real-time factor in force (1 under use_sim_time)."""
        return 1.0 if self.sim_time() else self.pacing.real_time_factor
