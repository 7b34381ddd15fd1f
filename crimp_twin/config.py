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

"""Read parameter files (YAML) into validated ToolParams; the shell side of the core."""

import copy
import os
import sys

import yaml

from .files import UsageError
from .model.pack import Pack
from .model.params import ParamError, parse_bounds, ToolParams, voltage_problem
from .model.thermal import ThermalParams
# the bounds of every YAML read (parameter files here, a bag's in bag.rosbag2)
from .yamlbounds import clip, MAX_MESSAGE_VALUE, MAX_YAML_BYTES, problem, safe_load

DEFAULT_TOOL_FILE = 'm18_force_logic_12t.yaml'
# the connector every verb, the node and the studies crimp when none is named: the paper's
# validation crimp, a key of the packaged tool file's connectors
DEFAULT_CONNECTOR = '750mcm_cu_splice'
# the same tool calibrated with a pack in the loop (scripts/calibrate.py --battery), by pack
PACK_CALIBRATION_FILES = {'cp2.0': 'm18_force_logic_12t_pack.yaml'}
# battery packs (model/pack.py), by the name the CLI and the node take
PACK_FILES = {'cp2.0': 'pack_m18_cp2_0.yaml', 'xc5.0': 'pack_m18_xc5_0.yaml'}
DEFAULT_PACK = 'cp2.0'  # the pack of the paper's tool: the one a verb or the node takes unnamed
DEFAULT_THERMAL_FILE = 'thermal_m18.yaml'   # the tool's heat (model/thermal.py)


def config_dir():
    """
    Folder of the packaged configuration files.

    The ament index share folder when the package was installed by colcon (or apt),
    else the source tree's config/, else the data folder pip installed (under sys.prefix,
    or the prefix the package was installed into).
    """
    candidates = []
    try:  # an optional ROS package (ament), present in a ROS install
        from ament_index_python.packages import get_package_share_directory
        candidates.append(os.path.join(get_package_share_directory('crimp_twin'), 'config'))
    except Exception:  # noqa: B902  (no ament index, or package not in it)
        pass
    here = os.path.dirname(os.path.abspath(__file__))
    candidates.append(os.path.join(os.path.dirname(here), 'config'))
    candidates.append(os.path.join(sys.prefix, 'share', 'crimp_twin', 'config'))
    # pip --user or --prefix: PREFIX/lib/pythonX.Y/site-packages/crimp_twin beside
    # PREFIX/share/crimp_twin
    prefix = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(here))))
    candidates.append(os.path.join(prefix, 'share', 'crimp_twin', 'config'))
    for cand in candidates:
        if os.path.isfile(os.path.join(cand, DEFAULT_TOOL_FILE)):
            return cand
    raise ParamError('cannot find the packaged config folder (looked in %s)'
                     % ', '.join(candidates))


REFERENCE_BAG = 'reference_750mcm'


def reference_bag():
    """
    Return the synthetic reference recording installed with the package, or None.

    share/crimp_twin/bags/ of an install (colcon or pip), else the source tree's
    test/data/: an example for ``validate`` after any install route.
    """
    try:
        share = os.path.dirname(config_dir())
    except ParamError:
        return None
    for cand in (os.path.join(share, 'bags', REFERENCE_BAG),
                 os.path.join(share, 'test', 'data', REFERENCE_BAG)):
        if os.path.isfile(os.path.join(cand, 'metadata.yaml')):
            return cand
    return None


def default_params_file():
    return os.path.join(config_dir(), DEFAULT_TOOL_FILE)


def pack_calibration_file(name='cp2.0'):
    """Return the tool file calibrated with pack ``name`` in the loop (PACK_CALIBRATION_FILES)."""
    if name not in PACK_CALIBRATION_FILES:
        raise ParamError('%s: no tool file is calibrated with this pack in the loop (there '
                         'is one for %s)' % (name, ', '.join(sorted(PACK_CALIBRATION_FILES))))
    return os.path.join(config_dir(), PACK_CALIBRATION_FILES[name])


def read_yaml(path):
    """Parse a YAML file within MAX_YAML_BYTES and the loader's bounds; ParamError naming it."""
    if os.path.exists(path) and not os.path.isfile(path):  # a FIFO or /dev/zero: no read
        raise ParamError('%s: not a regular file' % path)
    try:
        with open(path, 'rb') as fh:
            data = fh.read(MAX_YAML_BYTES + 1)
    except OSError as exc:
        raise ParamError('%s: cannot read (%s)' % (path, exc.strerror or exc)) from None
    if len(data) > MAX_YAML_BYTES:
        raise ParamError('%s: larger than %d KiB, not a parameter file'
                         % (path, MAX_YAML_BYTES >> 10))
    try:
        text = data.decode('utf-8')
    except UnicodeDecodeError as exc:
        raise ParamError('%s: not UTF-8 text (byte %d)' % (path, exc.start)) from None
    try:
        doc = safe_load(text)
    except yaml.YAMLError as exc:
        where, why = problem(exc)
        raise ParamError('%s:%s not valid YAML (%s)' % (path, where, why)) from None
    except RecursionError:  # (the depth bound stops the composer first)
        raise ParamError('%s: nested too deeply' % path) from None
    return doc


def parse_override(text):
    """Split ``KEY=VALUE`` into (dotted key, YAML-parsed value)."""
    if '=' not in text:
        raise ParamError('override %r: expected KEY=VALUE, e.g. gear.ratio=25' % text)
    key, value = text.split('=', 1)
    key = key.strip()
    if not key or any(not part for part in key.split('.')):
        raise ParamError('override %r: empty parameter path' % text)
    try:
        parsed = safe_load(value)
    except yaml.YAMLError:
        raise ParamError('override %r: value is not a number or YAML scalar'
                         % clip(text)) from None
    if isinstance(parsed, str):
        # YAML 1.1 reads '1e7' as a string; a plain float literal is meant
        try:
            parsed = float(parsed)
        except ValueError:
            pass
    return key, parsed


def apply_overrides(doc, overrides):
    """
    Return a copy of the raw document with ``[(dotted.key, value), ...]`` applied.

    The key addresses a parameter entry (its ``value`` is replaced), e.g.
    ``gear.ratio`` or ``connectors.750mcm_cu_splice.exponent``.
    """
    doc = copy.deepcopy(doc)
    for key, value in overrides:
        node = doc
        parts = key.split('.')
        for i, part in enumerate(parts):
            if not isinstance(node, dict) or part not in node:
                raise ParamError('unknown parameter path %r (no %r in %s)'
                                 % (key, part, '.'.join(parts[:i]) or 'the file'))
            if i == len(parts) - 1:
                entry = node[part]
                if isinstance(entry, dict) and 'value' in entry:
                    entry['value'] = value
                elif not isinstance(entry, dict):
                    node[part] = value
                else:
                    raise ParamError('parameter path %r names a section, not a value' % key)
            node = node[part]
    return doc


def load_tool(path=None, overrides=()):
    """Load and validate a tool parameter file (default: the packaged M18 file)."""
    path = path or default_params_file()
    doc = read_yaml(path)
    if overrides:
        doc = apply_overrides(doc, [parse_override(o) if isinstance(o, str) else o
                                    for o in overrides])
    try:
        return ToolParams.from_mapping(doc)
    except ParamError as exc:
        raise ParamError('%s: %s' % (path, clip(exc, 4 * MAX_MESSAGE_VALUE))) from None
    except RecursionError:
        raise ParamError('%s: nested too deeply' % path) from None


def load_pack(name_or_path, *, soc=None, temperature_c=None):
    """
    Load and validate a pack file: a name of PACK_FILES or a path; optionally set its state.

    ``soc`` (one value, or one per cell) and ``temperature_c`` replace the file's
    ``state``; every value is checked before the pack is returned (nothing half-applied).
    """
    path = name_or_path
    if name_or_path in PACK_FILES:
        path = os.path.join(config_dir(), PACK_FILES[name_or_path])
    doc = read_yaml(path)
    try:
        found = Pack.from_mapping(doc)
        if soc is not None or temperature_c is not None:
            found = found.with_state(soc=soc, temperature_c=temperature_c)
        return found
    except ParamError as exc:
        raise ParamError('%s: %s' % (path, clip(exc, 4 * MAX_MESSAGE_VALUE))) from None


def load_thermal(path=None):
    """Load and validate a thermal file (default: the packaged one)."""
    path = path or os.path.join(config_dir(), DEFAULT_THERMAL_FILE)
    doc = read_yaml(path)
    try:
        return ThermalParams.from_mapping(doc)
    except ParamError as exc:
        raise ParamError('%s: %s' % (path, clip(exc, 400))) from None


def bounded_parameters(doc):
    """
    Return ``{dotted.key: (value, lo, hi, basis)}`` for every entry that declares bounds.

    ``doc`` is a raw parameter document (``read_yaml``); the keys are the ``--set`` paths,
    e.g. ``pump.eccentric_m`` or ``connectors.750mcm_cu_splice.exponent``.
    """
    found = {}

    def walk(node, path):
        if not isinstance(node, dict):
            return
        if 'value' in node and 'unit' in node:
            b = parse_bounds(node, path)
            if b is not None:
                found[path] = (node['value'],) + b
            return
        for key, sub in node.items():
            walk(sub, '%s.%s' % (path, key) if path else str(key))

    walk(doc, '')
    return found


def check_connector(tool, name):
    """Return ``name`` if the tool has that application load; UsageError otherwise."""
    if name not in tool.connectors:
        raise UsageError('unknown connector %r (known: %s)'
                         % (name, ', '.join(sorted(tool.connectors))))
    return name


def check_voltage(tool, value, option='--voltage'):
    """Return ``value`` (None passes) if the tool's pack can have it; UsageError otherwise."""
    problem = None if value is None else voltage_problem(tool, value)
    if problem is not None:
        raise UsageError('%s: %s' % (option, problem))
    return value
