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

"""``python -m crimp_twin COMMAND [args]`` and ``crimp-twin COMMAND``: every tool in one."""

import ast
import importlib
import importlib.util
import sys

from . import __version__
from .cli import COMMANDS

PROG = 'crimp-twin'


def summary(command):
    """Return the one-line summary of a command: its module docstring, read, not imported."""
    spec = importlib.util.find_spec('crimp_twin.cli.' + command)
    with open(spec.origin, 'r', encoding='utf-8') as fh:
        doc = ast.get_docstring(ast.parse(fh.read())) or ''
    line = doc.strip().splitlines()[0] if doc.strip() else ''
    # the docstrings open with ```name ARGS``: what it does.``
    return line.split(': ', 1)[1] if line.startswith('``') and ': ' in line else line


def usage():
    width = max(len(c) for c in COMMANDS)
    lines = ['usage: %s [--version] COMMAND [options]' % PROG, '',
             'The crimp_twin tools (COMMAND --help for the options of each):', '']
    lines += ['  %-*s  %s' % (width, c, summary(c)) for c in COMMANDS]
    return '\n'.join(lines)


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv:
        print(usage(), file=sys.stderr)
        return 2
    if argv[0] in ('-h', '--help'):
        print(usage())
        return 0
    if argv[0] == '--version':
        print('%s %s' % (PROG, __version__))
        return 0
    if argv[0] not in COMMANDS:
        print('usage: %s [--version] {%s} [options]' % (PROG, ','.join(COMMANDS)),
              file=sys.stderr)
        print('%s: error: unknown command %r' % (PROG, argv[0]), file=sys.stderr)
        return 2
    module = importlib.import_module('crimp_twin.cli.' + argv[0])
    return module.main(argv[1:])


if __name__ == '__main__':
    sys.exit(main())
