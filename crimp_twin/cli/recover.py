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

"""``recover``: turn an interrupted recording or a damaged bag into a readable bag."""

import sys

from .common import EXIT_OK, run_main, UsageError
from ..bag.errors import BagError
from ..bag.recover import recover

DESCRIPTION = ('Recover a recording that was killed, failed or damaged (DIR.partial, left by '
               'sim -p record_bag:=DIR): every MCAP chunk that reads whole (before and after '
               'a damaged one) or committed sqlite3 transaction is written into a new, '
               'readable bag DIR with its metadata; what was skipped is reported. A damaged '
               'bag DIR (truncated, corrupt) is recovered into DIR.recovered.')


def add_arguments(parser):
    parser.add_argument('partial', metavar='DIR.partial',
                        help='the interrupted recording, or a damaged bag folder DIR')
    parser.add_argument('-o', '--output', metavar='DIR',
                        help='bag folder to create (default: DIR.partial without .partial; '
                             'DIR.recovered for a bag DIR)')


def body(args):
    try:
        report = recover(args.partial, args.output)
    except BagError as exc:
        raise UsageError(str(exc)) from None
    print('\n'.join(report.lines()))
    return EXIT_OK


def main(argv=None):
    return run_main('recover', add_arguments, body, sys.argv[1:] if argv is None else argv,
                    DESCRIPTION, kernels=False)


if __name__ == '__main__':
    sys.exit(main())
