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

"""Copyright and license check: ament_copyright where installed, else an equivalent check."""

import os
import re

import pytest

try:
    from ament_copyright.main import main as ament_copyright_main
except ImportError:  # ament_copyright is not published as a wheel
    ament_copyright_main = None

# What is checked, relative to the repository root (missing entries are skipped).
CHECKED_DIRS = ['crimp_twin', 'test', 'bench', 'scripts']
CHECKED_FILES = ['setup.py']

# The header every .py file starts with (after an optional shebang / coding line): one or
# more copyright lines, then the standard Apache-2.0 notice that ament_copyright recognises.
COPYRIGHT_LINE = re.compile(
    r'^# Copyright (?:\(c\) )?\d{4}(?:-\d{4})?(?:, ?\d{4}(?:-\d{4})?)* \S.*$')
APACHE_2_NOTICE = (
    '#',
    '# Licensed under the Apache License, Version 2.0 (the "License");',
    '# you may not use this file except in compliance with the License.',
    '# You may obtain a copy of the License at',
    '#',
    '#     http://www.apache.org/licenses/LICENSE-2.0',
    '#',
    '# Unless required by applicable law or agreed to in writing, software',
    '# distributed under the License is distributed on an "AS IS" BASIS,',
    '# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.',
    '# See the License for the specific language governing permissions and',
    '# limitations under the License.',
)

REPO_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def header_problem(text):
    """Return why `text` lacks the copyright / license header, or None if it has it."""
    lines = text.splitlines()
    if not lines:
        return None  # an empty file has nothing to license (as ament_copyright)
    i = 0
    while i < len(lines) and (lines[i].startswith('#!') or re.match(r'^#.*coding[:=]', lines[i])):
        i += 1
    while i < len(lines) and not lines[i].strip():
        i += 1
    if i == len(lines) or not COPYRIGHT_LINE.match(lines[i]):
        return 'no "# Copyright YYYY holder" line at the top'
    while i < len(lines) and COPYRIGHT_LINE.match(lines[i]):
        i += 1
    if tuple(lines[i:i + len(APACHE_2_NOTICE)]) != APACHE_2_NOTICE:
        return 'no Apache-2.0 license notice after the copyright line'
    return None


def python_files(root):
    """List the .py files that must carry the header, relative to `root`."""
    found = [f for f in CHECKED_FILES if os.path.isfile(os.path.join(root, f))]
    for top in CHECKED_DIRS:
        for dirpath, dirnames, filenames in os.walk(os.path.join(root, top)):
            dirnames[:] = sorted(d for d in dirnames if d[0] not in '._')
            found += [
                os.path.relpath(os.path.join(dirpath, f), root)
                for f in sorted(filenames) if f.endswith('.py')]
    return found


@pytest.mark.copyright
@pytest.mark.linter
def test_copyright():
    if ament_copyright_main is not None:
        paths = [p for p in CHECKED_DIRS + CHECKED_FILES + ['LICENSE', 'CONTRIBUTING.md']
                 if os.path.exists(os.path.join(REPO_ROOT, p))]
        cwd = os.getcwd()
        os.chdir(REPO_ROOT)
        try:
            rc = ament_copyright_main(argv=paths)
        finally:
            os.chdir(cwd)
        assert rc == 0, 'Found errors'
        return
    problems = []
    for path in python_files(REPO_ROOT):
        with open(os.path.join(REPO_ROOT, path), encoding='utf-8') as f:
            problem = header_problem(f.read())
        if problem:
            problems.append('%s: %s' % (path, problem))
    with open(os.path.join(REPO_ROOT, 'LICENSE'), encoding='utf-8') as f:
        if 'Apache License\n' not in f.read(200):
            problems.append('LICENSE: not the Apache License 2.0 text')
    assert not problems, 'Found errors:\n' + '\n'.join(problems)


def _header(holder='2026 crimp_twin contributors'):
    return '\n'.join(('# Copyright ' + holder,) + APACHE_2_NOTICE) + '\n'


@pytest.mark.parametrize('text', [
    _header() + '\nimport os\n',
    '#!/usr/bin/env python3\n' + _header(),
    '#!/usr/bin/env python3\n# -*- coding: utf-8 -*-\n\n' + _header(),
    _header('2025-2026 Someone Else').replace(
        '#\n', '# Copyright 2026 crimp_twin contributors\n#\n', 1),
    '',
])
def test_header_check_accepts(text):
    assert header_problem(text) is None


@pytest.mark.parametrize('text, reason', [
    ('import os\n', 'Copyright'),
    ('"""Docstring first."""\n' + _header(), 'Copyright'),
    ('# Copyright crimp_twin contributors\n' + '\n'.join(APACHE_2_NOTICE), 'Copyright'),
    ('# Copyright 2026 crimp_twin contributors\n\nimport os\n', 'Apache'),
    (_header().replace('"AS IS"', 'AS IS'), 'Apache'),
])
def test_header_check_rejects(text, reason):
    assert reason in header_problem(text)
