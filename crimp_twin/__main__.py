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

"""``python -m crimp_twin COMMAND [args]``: the executables without a ROS install."""

import importlib
import sys

from .cli import COMMANDS


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv or argv[0] in ('-h', '--help') or argv[0] not in COMMANDS:
        print('usage: python -m crimp_twin {%s} [options]' % ','.join(COMMANDS),
              file=sys.stderr if argv and argv[0] not in ('-h', '--help') else sys.stdout)
        if argv and argv[0] not in ('-h', '--help'):
            print('python -m crimp_twin: error: unknown command %r' % argv[0], file=sys.stderr)
            return 2
        return 0 if argv else 2
    module = importlib.import_module('crimp_twin.cli.' + argv[0])
    return module.main(argv[1:])


if __name__ == '__main__':
    sys.exit(main())
