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
Frozen, validated parameter structures, one per subsystem, and their packing.

Every field is SI, its unit in the name and in the field metadata.  ``from_mapping``
builds a structure from a plain mapping of ``key -> {value, unit, provenance}`` (as the
YAML shell reads it) and rejects missing keys, unknown keys, wrong types, wrong units
and non-physical values with an error naming the key and the value.  Nothing falls
back to a default.
"""

import dataclasses
import math
from typing import Dict, Tuple

import numpy as np

from .states import (F, LOAD_NONE, LOAD_POWER_LAW, LOAD_TABLE, MAX_TABLE, N_PARAMS, P, V,
                     VALVE_SIZE)

PROVENANCE_KINDS = ('paper', 'derived', 'fitted', 'assumed')


class ParamError(ValueError):
    """A parameter file or value is unusable; the message names the key and value."""


def param_field(unit, check):
    return dataclasses.field(metadata={'unit': unit, 'check': check})


_CHECKS = {
    'pos': (lambda v: v > 0.0, 'must be > 0'),
    'nonneg': (lambda v: v >= 0.0, 'must be >= 0'),
    'eff': (lambda v: 0.0 < v <= 1.0, 'must be in (0, 1]'),
    'frac': (lambda v: 0.0 <= v < 1.0, 'must be in [0, 1)'),
    'poly': (lambda v: 1.0 <= v <= 1.67, 'must be in [1, 1.67] (isothermal to adiabatic)'),
    'ge1': (lambda v: v >= 1.0, 'must be >= 1'),
    'any': (lambda v: True, ''),
}


# What the arithmetic carries: a term of the model multiplies or divides up to about ten
# parameters (Eq. 22 alone: pi d_pp^2 p_pmax e / (4 R_GT)), so a nonzero value within
# 1e-30 to 1e30 in magnitude keeps every such term inside float64's 1e-308 to 1e308.
# SI values of a hand tool span 1e-13 (leakage conductance) to 2e9 (end-stop stiffness).
MAGNITUDE = (1e-30, 1e30)


def check_number(where, value, check):
    """Return ``value`` as a float if finite, of a carried magnitude and passing ``check``."""
    value = float(value)
    if not math.isfinite(value):
        raise ParamError('%s: must be finite, got %r' % (where, value))
    ok, why = _CHECKS[check]
    if not ok(value):
        raise ParamError('%s: %s, got %r' % (where, why or 'finite', value))
    if value != 0.0 and not MAGNITUDE[0] <= abs(value) <= MAGNITUDE[1]:
        low, high = MAGNITUDE
        raise ParamError('%s: must be 0 or of magnitude %g to %g (what the arithmetic of '
                         'the model carries), got %r' % (where, low, high, value))
    return value


def check_sections(mapping, what, valid, order=None):
    """
    Refuse a whole document that is not a mapping of the sections ``valid`` (ParamError).

    ``what`` names the document in the error ('pack file'); the first missing section is
    the first of ``order`` (default: ``valid``) the mapping lacks.
    """
    if not isinstance(mapping, dict):
        raise ParamError('%s: expected a mapping at the top level' % what)
    unknown = sorted(set(mapping) - set(valid))
    if unknown:
        raise ParamError('%s: unknown section (valid: %s)' % (unknown[0], ', '.join(valid)))
    missing = [sec for sec in (order or valid) if sec not in mapping]
    if missing:
        raise ParamError('%s: missing section' % missing[0])


class Validated:
    """Mixin: type, finiteness and range checks of every float field."""

    def __post_init__(self):
        for fld in dataclasses.fields(self):
            check = fld.metadata.get('check')
            if check is None:
                continue
            value = getattr(self, fld.name)
            where = '%s.%s' % (self.section, fld.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ParamError('%s: expected a number, got %r' % (where, value))
            object.__setattr__(self, fld.name, check_number(where, value, check))
        self._check_relations()

    def _check_relations(self):
        pass

    @classmethod
    def from_mapping(cls, mapping, section=None):
        """Build from ``{key: {value, unit, provenance}}``; reject anything else."""
        section = section or cls.__dataclass_fields__['section'].default
        if not isinstance(mapping, dict):
            raise ParamError('%s: expected a mapping of parameters, got %r'
                             % (section, type(mapping).__name__))
        names = [f.name for f in dataclasses.fields(cls) if 'unit' in f.metadata]
        retired = sorted(set(mapping) & set(getattr(cls, 'RETIRED', {})))
        if retired:
            raise ParamError('%s.%s: %s' % (section, retired[0], cls.RETIRED[retired[0]]))
        unknown = sorted(set(mapping) - set(names))
        if unknown:
            raise ParamError('%s.%s: unknown key (valid keys: %s)'
                             % (section, unknown[0], ', '.join(names)))
        missing = [n for n in names if n not in mapping]
        if missing:
            raise ParamError('%s.%s: missing key' % (section, missing[0]))
        kwargs = {}
        for fld in dataclasses.fields(cls):
            if 'unit' not in fld.metadata:
                continue
            kwargs[fld.name] = parse_entry(mapping[fld.name], '%s.%s' % (section, fld.name),
                                           fld.metadata['unit'])
        return cls(section=section, **kwargs)


ENTRY_FIELDS = ('value', 'unit', 'provenance')
BOUND_FIELDS = ('bounds', 'basis')


def parse_bounds(entry, where):
    """
    Return ``(lo, hi, basis)`` of an entry that declares calibration bounds, else None.

    An entry that calibration may move carries ``bounds: [lo, hi]`` (lo < hi, finite)
    and ``basis``: why those bounds are physically plausible.  The calibration never
    leaves them; a user's ``--set`` may (a what-if is not a fit).
    """
    if 'bounds' not in entry and 'basis' not in entry:
        return None
    if 'bounds' not in entry or 'basis' not in entry:
        raise ParamError('%s: bounds and basis come together (missing %r)'
                         % (where, 'basis' if 'bounds' in entry else 'bounds'))
    b = entry['bounds']
    if (not isinstance(b, list) or len(b) != 2
            or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in b)
            or not all(math.isfinite(v) for v in b) or not b[0] < b[1]):
        raise ParamError('%s.bounds: expected [lo, hi] with finite lo < hi, got %s'
                         % (where, short_repr(b)))
    if not isinstance(entry['basis'], str) or not entry['basis'].strip():
        raise ParamError('%s.basis: expected a sentence saying why the bounds are plausible'
                         % where)
    return float(b[0]), float(b[1]), entry['basis']


def short_repr(value, limit=80):
    """``repr`` cut to ``limit`` characters, for error messages about user data."""
    text = repr(value)
    return text if len(text) <= limit else text[:limit - 3] + '...'


def parse_entry(entry, where, unit):
    """Check one ``{value, unit, provenance[, bounds, basis]}`` entry; return its value."""
    if not isinstance(entry, dict):
        raise ParamError('%s: expected {value, unit, provenance}, got %s'
                         % (where, short_repr(entry)))
    keys = set(entry)
    allowed = set(ENTRY_FIELDS) | set(BOUND_FIELDS)
    if not set(ENTRY_FIELDS) <= keys <= allowed:
        extra = sorted(keys - allowed)
        lack = sorted(set(ENTRY_FIELDS) - keys)
        what = ('unknown field %r' % extra[0]) if extra else ('missing field %r' % lack[0])
        raise ParamError('%s: %s (need value, unit, provenance; optional bounds with basis)'
                         % (where, what))
    parse_bounds(entry, where)
    if entry['unit'] != unit:
        raise ParamError('%s: unit must be %r, got %r' % (where, unit, entry['unit']))
    prov = entry['provenance']
    if not isinstance(prov, str) or not prov.strip().split(':')[0] in PROVENANCE_KINDS:
        raise ParamError('%s: provenance must start with one of %s, got %r'
                         % (where, '/'.join(PROVENANCE_KINDS), prov))
    value = entry['value']
    if unit.startswith('list'):
        if not isinstance(value, list):
            raise ParamError('%s: expected a list of numbers, got %r' % (where, value))
        for item in value:
            if isinstance(item, bool) or not isinstance(item, (int, float)):
                raise ParamError('%s: expected numbers, got %r' % (where, item))
        return tuple(float(v) for v in value)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParamError('%s: expected a number, got %r' % (where, value))
    return value


@dataclasses.dataclass(frozen=True)
class MotorParams(Validated):
    """Field-controlled DC motor (Eqs. 3-4) and linear current model (Eq. 5)."""

    inductance_h: float = param_field('H', 'pos')
    resistance_ohm: float = param_field('ohm', 'pos')
    back_emf_v_s_per_rad: float = param_field('V s/rad', 'pos')
    torque_constant_n_m_per_a: float = param_field('N m/A', 'pos')
    inertia_kg_m2: float = param_field('kg m^2', 'pos')
    damping_n_m_s_per_rad: float = param_field('N m s/rad', 'nonneg')
    current_slope_a_per_n_m: float = param_field('A/(N m)', 'pos')
    current_offset_a: float = param_field('A', 'nonneg')
    current_torque_smoothing_n_m: float = param_field('N m', 'pos')
    section: str = dataclasses.field(default='motor', repr=False, compare=False)

    def _check_relations(self):
        # V c_is T >= T omega for omega <= V / K_b: the linear current model must not
        # deliver more mechanical than electrical power.
        if self.current_slope_a_per_n_m * self.back_emf_v_s_per_rad < 1.0:
            raise ParamError(
                'motor.current_slope_a_per_n_m: must be >= 1/back_emf_v_s_per_rad = %.4g '
                'or the motor would deliver more power than it draws, got %r'
                % (1.0 / self.back_emf_v_s_per_rad, self.current_slope_a_per_n_m))


@dataclasses.dataclass(frozen=True)
class GearParams(Validated):
    """Gear train (Eqs. 6-7)."""

    ratio: float = param_field('1', 'pos')
    efficiency: float = param_field('1', 'eff')
    torque_smoothing_n_m: float = param_field('N m', 'pos')
    section: str = dataclasses.field(default='gear', repr=False, compare=False)


@dataclasses.dataclass(frozen=True)
class PumpParams(Validated):
    """Radial piston pump (Eqs. 8-10)."""

    piston_diameter_m: float = param_field('m', 'pos')
    eccentric_m: float = param_field('m', 'pos')
    piston_mass_kg: float = param_field('kg', 'pos')
    piston_damping_per_circumference_n_s_per_m2: float = param_field('N s/m^2', 'nonneg')
    seal_coulomb_friction_per_circumference_n_per_m: float = param_field('N/m', 'nonneg')
    seal_pressure_friction_per_circumference_m: float = param_field('m', 'nonneg')
    seal_friction_velocity_m_s: float = param_field('m/s', 'pos')
    leakage_conductance_per_circumference_m2_per_pa_s: float = param_field('m^2/(Pa s)', 'nonneg')
    dead_volume_m3: float = param_field('m^3', 'pos')
    section: str = dataclasses.field(default='pump', repr=False, compare=False)

    @property
    def piston_area_m2(self):
        return math.pi * self.piston_diameter_m ** 2 / 4.0

    @property
    def circumference_m(self):
        return math.pi * self.piston_diameter_m

    @property
    def piston_damping_n_s_per_m(self):
        """c_p: viscous shear in the piston clearance scales with its circumference."""
        return self.piston_damping_per_circumference_n_s_per_m2 * self.circumference_m

    @property
    def seal_coulomb_friction_n(self):
        """Coulomb seal friction force: preload of a seal scales with its length."""
        return self.seal_coulomb_friction_per_circumference_n_per_m * self.circumference_m

    @property
    def seal_pressure_friction_m2(self):
        """Seal friction per pascal of chamber pressure: contact width x coefficient x length."""
        return self.seal_pressure_friction_per_circumference_m * self.circumference_m

    @property
    def leakage_conductance_m3_per_pa_s(self):
        """Annular leakage c^3 / (12 mu L) per unit circumference, times the circumference."""
        return (self.leakage_conductance_per_circumference_m2_per_pa_s
                * self.circumference_m)


@dataclasses.dataclass(frozen=True)
class CheckValveParams(Validated):
    """Spring-loaded ball check valve (Eqs. 12-14)."""

    ball_diameter_m: float = param_field('m', 'pos')
    seat_diameter_m: float = param_field('m', 'pos')
    ball_mass_kg: float = param_field('kg', 'pos')
    damping_n_s_per_m: float = param_field('N s/m', 'nonneg')
    spring_rate_n_per_m: float = param_field('N/m', 'pos')
    spring_preload_m: float = param_field('m', 'nonneg')
    lift_max_m: float = param_field('m', 'pos')
    leakage_area_m2: float = param_field('m^2', 'nonneg')
    section: str = dataclasses.field(default='check_valve', repr=False, compare=False)
    # keys of earlier parameter files, refused with the reason
    RETIRED = dict.fromkeys(
        ('contact_stiffness_n_per_m', 'contact_damping_n_s_per_m', 'contact_smoothing_m'),
        'no longer a parameter: the ball seat and lift stop are rigid, with plastic impacts '
        'located as events, since issue 22 (docs/model.md); delete the key')

    def _check_relations(self):
        if self.seat_diameter_m >= self.ball_diameter_m:
            raise ParamError('%s.seat_diameter_m: must be smaller than ball_diameter_m '
                             '(%r), got %r' % (self.section, self.ball_diameter_m,
                                               self.seat_diameter_m))


@dataclasses.dataclass(frozen=True)
class FluidParams(Validated):
    """Hydraulic oil with entrained air (Eq. 11) and orifice law (Eq. 2)."""

    density_kg_per_m3: float = param_field('kg/m^3', 'pos')
    liquid_bulk_modulus_pa: float = param_field('Pa', 'pos')
    air_fraction: float = param_field('1', 'frac')
    polytropic_index: float = param_field('1', 'poly')
    atmospheric_pressure_pa: float = param_field('Pa', 'pos')
    discharge_coefficient: float = param_field('1', 'eff')
    transition_pressure_pa: float = param_field('Pa', 'pos')
    min_absolute_pressure_pa: float = param_field('Pa', 'pos')
    reservoir_pressure_pa: float = param_field('Pa', 'nonneg')
    section: str = dataclasses.field(default='fluid', repr=False, compare=False)

    def _check_relations(self):
        if self.min_absolute_pressure_pa >= self.atmospheric_pressure_pa:
            raise ParamError('fluid.min_absolute_pressure_pa: must be below '
                             'atmospheric_pressure_pa, got %r' % self.min_absolute_pressure_pa)


@dataclasses.dataclass(frozen=True)
class CylinderParams(Validated):
    """Single-acting spring-return cylinder (Eqs. 15-16) and return valve."""

    ram_diameter_m: float = param_field('m', 'pos')
    ram_mass_kg: float = param_field('kg', 'pos')
    ram_damping_n_s_per_m: float = param_field('N s/m', 'nonneg')
    spring_rate_n_per_m: float = param_field('N/m', 'nonneg')
    spring_preload_m: float = param_field('m', 'nonneg')
    dead_volume_m3: float = param_field('m^3', 'pos')
    stroke_m: float = param_field('m', 'pos')
    end_stop_stiffness_n_per_m: float = param_field('N/m', 'pos')
    end_stop_damping_n_s_per_m: float = param_field('N s/m', 'nonneg')
    end_stop_smoothing_m: float = param_field('m', 'pos')
    return_valve_area_m2: float = param_field('m^2', 'pos')
    relief_cracking_pressure_pa: float = param_field('Pa', 'pos')
    relief_full_open_pressure_pa: float = param_field('Pa', 'pos')
    relief_valve_area_m2: float = param_field('m^2', 'pos')
    section: str = dataclasses.field(default='cylinder', repr=False, compare=False)

    def _check_relations(self):
        if self.relief_full_open_pressure_pa <= self.relief_cracking_pressure_pa:
            raise ParamError('cylinder.relief_full_open_pressure_pa: must be above '
                             'relief_cracking_pressure_pa (%r Pa), got %r'
                             % (self.relief_cracking_pressure_pa,
                                self.relief_full_open_pressure_pa))

    @property
    def ram_area_m2(self):
        return math.pi * self.ram_diameter_m ** 2 / 4.0


@dataclasses.dataclass(frozen=True)
class ElectronicsParams(Validated):
    """Pressure sensor and motor cutoff of the tool electronics."""

    sensor_range_pa: float = param_field('Pa', 'pos')
    sensor_resolution_pa: float = param_field('Pa', 'nonneg')
    sensor_noise_pa: float = param_field('Pa', 'nonneg')
    sensor_seed: float = param_field('1', 'nonneg')
    sample_period_s: float = param_field('s', 'pos')
    cutoff_pressure_pa: float = param_field('Pa', 'pos')
    section: str = dataclasses.field(default='electronics', repr=False, compare=False)

    def _check_relations(self):
        if self.cutoff_pressure_pa > self.sensor_range_pa:
            raise ParamError('electronics.cutoff_pressure_pa: must be within the sensor '
                             'range (%r Pa), got %r' % (self.sensor_range_pa,
                                                        self.cutoff_pressure_pa))
        if self.sensor_seed != int(self.sensor_seed):
            raise ParamError('electronics.sensor_seed: must be an integer, got %r'
                             % self.sensor_seed)


@dataclasses.dataclass(frozen=True)
class BatteryParams(Validated):
    """Battery pack: nominal voltage and usable energy."""

    nominal_voltage_v: float = param_field('V', 'pos')
    pack_energy_j: float = param_field('J', 'pos')
    max_voltage_v: float = param_field('V', 'pos')
    section: str = dataclasses.field(default='battery', repr=False, compare=False)


def voltage_problem(tool, value):
    """
    Return why a battery voltage [V] is not one the tool's pack can have, or None.

    The rule of every voltage the tool is given: the node's battery_voltage input and
    Crimp goals, a bag's recorded voltage, the tools' --voltage.
    """
    if not math.isfinite(value):
        return 'not finite (%r)' % value
    if value < 0.0:
        return 'negative (%g V)' % value
    if value > tool.battery.max_voltage_v:
        return 'above the pack maximum %g V, got %r V' % (tool.battery.max_voltage_v, value)
    return None


@dataclasses.dataclass(frozen=True)
class SolverParams(Validated):
    """Integrator settings (Rodas4 with error control)."""

    rtol: float = param_field('1', 'pos')
    atol_scale: float = param_field('1', 'pos')
    max_step_s: float = param_field('s', 'pos')
    time_limit_s: float = param_field('s', 'pos')
    output_period_s: float = param_field('s', 'pos')
    section: str = dataclasses.field(default='solver', repr=False, compare=False)


@dataclasses.dataclass(frozen=True)
class LoadParams:
    """Application load model F_A(x_r), chosen by connector name."""

    name: str
    model: str
    contact_position_m: float = 0.0
    rated_force_n: float = 0.0
    travel_to_rated_m: float = 1.0
    exponent: float = 1.0
    smoothing_m: float = 1e-5
    position_m: Tuple[float, ...] = ()
    force_n: Tuple[float, ...] = ()

    MODELS = {
        'none': {},
        'power_law': {'contact_position_m': ('m', 'nonneg'), 'rated_force_n': ('N', 'pos'),
                      'travel_to_rated_m': ('m', 'pos'), 'exponent': ('1', 'ge1'),
                      'smoothing_m': ('m', 'pos')},
        'table': {'position_m': ('list m', None), 'force_n': ('list N', None)},
    }

    @classmethod
    def from_mapping(cls, name, mapping):
        where = 'connectors.%s' % name
        if not isinstance(mapping, dict) or 'model' not in mapping:
            raise ParamError('%s: expected a mapping with a "model" key' % where)
        model = mapping['model']
        if model not in cls.MODELS:
            raise ParamError('%s.model: unknown load model %r (valid: %s)'
                             % (where, model, ', '.join(cls.MODELS)))
        spec = cls.MODELS[model]
        keys = set(mapping) - {'model', 'description'}
        unknown = sorted(keys - set(spec))
        if unknown:
            raise ParamError('%s.%s: unknown key for model %r' % (where, unknown[0], model))
        missing = sorted(set(spec) - keys)
        if missing:
            raise ParamError('%s.%s: missing key for model %r' % (where, missing[0], model))
        kwargs = {}
        for key, (unit, check) in spec.items():
            value = parse_entry(mapping[key], '%s.%s' % (where, key), unit)
            if check is not None:
                value = check_number('%s.%s' % (where, key), value, check)
            kwargs[key] = value
        obj = cls(name=name, model=model, **kwargs)
        obj.check()
        return obj

    def check(self):
        where = 'connectors.%s' % self.name
        if self.model != 'table':
            return
        xs, fs = self.position_m, self.force_n
        if len(xs) != len(fs) or not 2 <= len(xs) <= MAX_TABLE:
            raise ParamError('%s: position_m and force_n need the same length, 2 to %d '
                             'points, got %d and %d' % (where, MAX_TABLE, len(xs), len(fs)))
        if any(not math.isfinite(v) for v in xs + fs):
            raise ParamError('%s: table values must be finite' % where)
        if any(b <= a for a, b in zip(xs, xs[1:])):
            raise ParamError('%s.position_m: must increase strictly, got %r' % (where, xs))
        if any(f < 0.0 for f in fs):
            raise ParamError('%s.force_n: must be >= 0, got %r' % (where, fs))


@dataclasses.dataclass(frozen=True)
class ToolParams:
    """All parameters of one tool."""

    name: str
    motor: MotorParams
    gear: GearParams
    pump: PumpParams
    inlet_valve: CheckValveParams
    outlet_valve: CheckValveParams
    fluid: FluidParams
    cylinder: CylinderParams
    electronics: ElectronicsParams
    battery: BatteryParams
    solver: SolverParams
    connectors: Dict[str, LoadParams]

    # No electric machine turns faster than about 1,000,000 rpm (the fastest spindle and
    # turbo-compressor motors reach a few 100,000 rpm); a battery voltage that would spin
    # the motor beyond that at no load is a unit or typing mistake, and the model's
    # arithmetic would not carry it either (a pump stroke shorter than the integrator's
    # smallest step: a step-size underflow, not a crimp).
    MAX_MOTOR_SPEED_RAD_S = 1.0e6 * 2.0 * math.pi / 60.0

    SECTIONS = {'motor': MotorParams, 'gear': GearParams, 'pump': PumpParams,
                'inlet_valve': CheckValveParams, 'outlet_valve': CheckValveParams,
                'fluid': FluidParams, 'cylinder': CylinderParams,
                'electronics': ElectronicsParams, 'battery': BatteryParams,
                'solver': SolverParams}

    @classmethod
    def from_mapping(cls, mapping):
        """Build from the whole parameter document (already parsed from YAML)."""
        check_sections(mapping, 'parameter file',
                       sorted(set(cls.SECTIONS) | {'tool', 'connectors'}),
                       ['tool', 'connectors'] + list(cls.SECTIONS))
        tool = mapping['tool']
        if not isinstance(tool, dict) or not isinstance(tool.get('name'), str):
            raise ParamError('tool.name: missing or not a string')
        kwargs = {name: klass.from_mapping(mapping[name], name)
                  for name, klass in cls.SECTIONS.items()}
        conns = mapping['connectors']
        if not isinstance(conns, dict) or not conns:
            raise ParamError('connectors: expected a non-empty mapping of connector models')
        kwargs['connectors'] = {str(k): LoadParams.from_mapping(str(k), v)
                                for k, v in conns.items()}
        return cls(name=tool['name'], **kwargs)

    def __post_init__(self):
        """Check the relations across sections (each section checked itself already)."""
        for name in ('nominal_voltage_v', 'max_voltage_v'):
            volts = getattr(self.battery, name)
            speed = volts / self.motor.back_emf_v_s_per_rad
            if not speed <= self.MAX_MOTOR_SPEED_RAD_S:
                raise ParamError(
                    'battery.%s: the no-load motor speed %s / motor.back_emf_v_s_per_rad '
                    '= %.4g rad/s must be at most %.4g rad/s (1,000,000 rpm), i.e. at most '
                    '%.4g V, got %r' % (name, name, speed, self.MAX_MOTOR_SPEED_RAD_S,
                                        self.voltage_ceiling_v(), volts))
        # the relief valve is the tool's last protection when the sensor fails ("only
        # actuated if the pressure sensor fails", the paper): it must stay shut while the
        # sensor and the cutoff work
        crack = self.cylinder.relief_cracking_pressure_pa
        if not crack > self.electronics.cutoff_pressure_pa:
            raise ParamError('cylinder.relief_cracking_pressure_pa: must be above the '
                             'cutoff, electronics.cutoff_pressure_pa = %r Pa, got %r'
                             % (self.electronics.cutoff_pressure_pa, crack))

    def voltage_ceiling_v(self):
        """Return the highest battery voltage the motor of this tool can be given [V]."""
        return self.MAX_MOTOR_SPEED_RAD_S * self.motor.back_emf_v_s_per_rad

    def connector(self, name):
        """Return the load model called ``name``; ParamError naming the valid ones."""
        if name not in self.connectors:
            raise ParamError('unknown connector %r (valid: %s)'
                             % (name, ', '.join(sorted(self.connectors))))
        return self.connectors[name]

    def replace(self, section, **changes):
        """Return a copy with fields of one section replaced (validated again)."""
        sub = dataclasses.replace(getattr(self, section), **changes)
        return dataclasses.replace(self, **{section: sub})


def _pack_valve(prm, base, v: CheckValveParams):
    rb = v.ball_diameter_m / 2.0
    rv = v.seat_diameter_m / 2.0
    prm[base + V.R_B] = rb
    prm[base + V.R_V] = rv
    prm[base + V.Z0] = math.sqrt(rb * rb - rv * rv)
    prm[base + V.M_B] = v.ball_mass_kg
    prm[base + V.C_B] = v.damping_n_s_per_m
    prm[base + V.K_CV] = v.spring_rate_n_per_m
    prm[base + V.X_CV] = v.spring_preload_m
    prm[base + V.X_MAX] = v.lift_max_m
    prm[base + V.A_LEAK] = v.leakage_area_m2
    prm[base + V.A_ORIF] = math.pi * rv * rv
    prm[base + V.APB_SEAT] = math.pi * rv * rv
    # Eq. 14 at the lift stop: r_p = r_b r_v / sqrt(r_v^2 + (z0 + x_max)^2)
    zm = prm[base + V.Z0] + v.lift_max_m
    rp = rb * rv / math.sqrt(rv * rv + zm * zm)
    prm[base + V.APB_STOP] = math.pi * rp * rp


def pack(tool: ToolParams, connector: str, cutoff_pressure_pa=None) -> np.ndarray:
    """Flatten the parameters and one connector's load into the compiled layout."""
    prm = np.zeros(N_PARAMS)
    m, g, pu, fl, cy, el = (tool.motor, tool.gear, tool.pump, tool.fluid, tool.cylinder,
                            tool.electronics)
    prm[P.L_F] = m.inductance_h
    prm[P.R_F] = m.resistance_ohm
    prm[P.K_B] = m.back_emf_v_s_per_rad
    prm[P.K_T] = m.torque_constant_n_m_per_a
    prm[P.I_M] = m.inertia_kg_m2
    prm[P.C_M] = m.damping_n_m_s_per_rad
    prm[P.C_IS] = m.current_slope_a_per_n_m
    prm[P.I_O] = m.current_offset_a
    prm[P.R_GT] = g.ratio
    prm[P.K_GEAR] = 1.0 / g.efficiency - 1.0
    prm[P.T_EPS] = g.torque_smoothing_n_m
    prm[P.ECC] = pu.eccentric_m
    prm[P.A_P] = pu.piston_area_m2
    prm[P.M_P] = pu.piston_mass_kg
    prm[P.C_P] = pu.piston_damping_n_s_per_m
    prm[P.V_PO] = pu.dead_volume_m3
    prm[P.F_SEAL_C] = pu.seal_coulomb_friction_n
    prm[P.F_SEAL_P] = pu.seal_pressure_friction_m2
    prm[P.V_SEAL] = pu.seal_friction_velocity_m_s
    prm[P.G_LEAK] = pu.leakage_conductance_m3_per_pa_s
    prm[P.I_EPS] = m.current_torque_smoothing_n_m
    prm[P.RHO] = fl.density_kg_per_m3
    prm[P.BETA_L] = fl.liquid_bulk_modulus_pa
    prm[P.ALPHA] = fl.air_fraction
    prm[P.N_POLY] = fl.polytropic_index
    prm[P.P_ATM] = fl.atmospheric_pressure_pa
    prm[P.C_D] = fl.discharge_coefficient
    prm[P.P_CR] = fl.transition_pressure_pa
    prm[P.P_MIN] = fl.min_absolute_pressure_pa
    prm[P.P_OR] = fl.reservoir_pressure_pa
    prm[P.SQ2RHO] = math.sqrt(2.0 / fl.density_kg_per_m3)
    prm[P.A_R] = cy.ram_area_m2
    prm[P.M_R] = cy.ram_mass_kg
    prm[P.C_R] = cy.ram_damping_n_s_per_m
    prm[P.K_R] = cy.spring_rate_n_per_m
    prm[P.X_RO] = cy.spring_preload_m
    prm[P.V_CO] = cy.dead_volume_m3
    prm[P.STROKE] = cy.stroke_m
    prm[P.K_STOP] = cy.end_stop_stiffness_n_per_m
    prm[P.C_STOP] = cy.end_stop_damping_n_s_per_m
    prm[P.D_STOP] = cy.end_stop_smoothing_m
    prm[P.A_RET] = cy.return_valve_area_m2
    prm[F.REL_CRACK] = cy.relief_cracking_pressure_pa
    prm[F.REL_FULL] = cy.relief_full_open_pressure_pa
    prm[F.REL_AREA] = cy.relief_valve_area_m2
    load = tool.connector(connector)
    kind = {'none': LOAD_NONE, 'power_law': LOAD_POWER_LAW, 'table': LOAD_TABLE}[load.model]
    prm[P.LD_KIND] = kind
    prm[P.LD_XC] = load.contact_position_m
    prm[P.LD_F] = load.rated_force_n
    prm[P.LD_TRAVEL] = load.travel_to_rated_m
    prm[P.LD_EXP] = load.exponent
    prm[P.LD_SMOOTH] = load.smoothing_m
    prm[P.LD_NTAB] = len(load.position_m)
    for j, (xv, fv) in enumerate(zip(load.position_m, load.force_n)):
        prm[P.LD_TAB_X + j] = xv
        prm[P.LD_TAB_F + j] = fv
    prm[P.SENS_RANGE] = el.sensor_range_pa
    prm[P.SENS_STEP] = el.sensor_resolution_pa
    prm[P.SENS_NOISE] = el.sensor_noise_pa
    prm[P.SENS_SEED] = el.sensor_seed
    prm[P.T_SAMPLE] = el.sample_period_s
    cut = el.cutoff_pressure_pa if cutoff_pressure_pa is None else float(cutoff_pressure_pa)
    if not (math.isfinite(cut) and 0.0 < cut <= el.sensor_range_pa):
        raise ParamError('cutoff pressure: must be in (0, %g] Pa, got %r'
                         % (el.sensor_range_pa, cut))
    prm[P.P_CUT] = cut
    _pack_valve(prm, P.VALVE_IN, tool.inlet_valve)
    _pack_valve(prm, P.VALVE_OUT, tool.outlet_valve)
    assert VALVE_SIZE == P.VALVE_OUT - P.VALVE_IN
    return prm
