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

"""Hostile parameter files: refused in one line, fast, with bounded memory (issue 11)."""

from crimp_twin import config
from crimp_twin.cli import crimp
from crimp_twin.model.params import ParamError
import pytest


def alias_bomb(levels=9, width=9):
    lines = ['a0: &x0 [%s]' % ','.join(['1'] * width)]
    for i in range(1, levels):
        lines.append('a%d: &x%d [%s]' % (i, i, ','.join(['*x%d' % (i - 1)] * width)))
    lines.append('gear: {ratio: {value: *x%d}}' % (levels - 1))
    return '\n'.join(lines) + '\n'


@pytest.mark.parametrize('content, words', [
    (alias_bomb(), r'line 2 not valid YAML \(aliases \(\*x0\) are not accepted'),
    ('[' * 100000 + ']' * 100000, 'nested deeper than 32 levels'),
    (b'gear: \xe9\xff\n', r'not UTF-8 text \(byte 6\)'),
    ('# padding\n' * (config.MAX_YAML_BYTES // 10 + 1), 'larger than 1024 KiB'),
])
def test_hostile_parameter_files_are_one_line_and_exit_2(tmp_path, capsys, content, words):
    path = tmp_path / 'hostile.yaml'
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content)
    with pytest.raises(ParamError, match=words):
        config.load_tool(str(path))
    assert crimp.main(['--params', str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and len(err) < 1200, err[:300]
    assert 'Traceback' not in err


def test_a_non_regular_file_is_not_read(tmp_path):
    with pytest.raises(ParamError, match='not a regular file'):
        config.load_tool('/dev/zero')
    with pytest.raises(ParamError, match='not a regular file'):
        config.load_tool(str(tmp_path))


def test_long_values_are_clipped_in_messages(tmp_path):
    path = tmp_path / 'long.yaml'
    text = open(config.default_params_file(), encoding='utf-8').read()
    path.write_text(text.replace('ratio: {value: ', 'ratio: {value: [%s], x: ' % (
        ','.join(['1.5'] * 50000)), 1))
    with pytest.raises(ParamError) as info:
        config.load_tool(str(path))
    assert len(str(info.value)) < 1000
    assert config.clip('a\nb' + 'c' * 500, 20) == 'a b' + 'c' * 12 + ' ...'


def test_overrides_refuse_aliases():
    with pytest.raises(ParamError, match='not a number or YAML scalar'):
        config.parse_override('gear.ratio=*x')


def test_the_defaults_named_once_are_in_the_packaged_files():
    """Issue 28 item 6: the default connector, pack and bag storage are each written once."""
    import os
    import yaml
    from crimp_twin.bag import storage
    from crimp_twin.node import settings
    assert config.DEFAULT_CONNECTOR in config.load_tool().connectors
    assert config.DEFAULT_PACK in config.PACK_FILES
    assert storage.DEFAULT_STORAGE in storage.STORAGES
    # config/sim.yaml holds the node's defaults (its own comment says so): the same names
    with open(os.path.join(config.config_dir(), 'sim.yaml'), encoding='utf-8') as fh:
        node = yaml.safe_load(fh)['/**']['ros__parameters']
    assert (node['connector'], node['battery_pack'], node['record_storage']) == (
        settings.DEFAULT_CONNECTOR, settings.DEFAULT_BATTERY_PACK, settings.DEFAULT_STORAGE)
    assert settings.STORAGES == storage.STORAGES
    # a storage file is known by its suffix, and only by one of the listed ones
    for name, ext in storage.EXTENSIONS.items():
        assert storage.storage_of_file('/bags/run/run_0' + ext) == name
    assert storage.storage_of_file('run.bag') is None
