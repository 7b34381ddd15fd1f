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

"""``compile``: compile the model's kernels into numba's cache, so no run compiles."""

import sys
import time

from .common import EXIT_FAIL, EXIT_OK, run_main
from .. import warmup
from ..model import _jit

DESCRIPTION = ('Compile every numba kernel the tools use into the cache (the package '
               "folder's __pycache__, else ~/.cache/crimp_twin, or NUMBA_CACHE_DIR). A colcon "
               'build does this after the install; after pip install run it once (about a '
               'minute), or the first run does it.')


def add_arguments(parser):
    parser.add_argument('--check', action='store_true',
                        help='only say whether the cache fits this machine (exit status 0 '
                             'if it does, 1 if not)')
    parser.add_argument('--quiet', action='store_true', help='no progress lines')


def _say(line):
    print(line, file=sys.stderr, flush=True)


def body(args):
    fits, why = _jit.cache_status()
    if args.check:
        print('compile: %s' % why)
        return EXIT_OK if fits else EXIT_FAIL
    if _jit.cache_folder() is None:
        _say('compile: error: %s' % why)
        return EXIT_FAIL
    if not args.quiet:
        _say('compile: %s; %s' % (why, 'loading every kernel' if fits else
                                  'compiling into %s' % _jit.cache_folder()))
    start = time.perf_counter()
    compiled = warmup.compile_all(progress=None if args.quiet else _say)
    loaded, _ = _jit.compile_counts()
    if not args.quiet:
        _say('compile: %d kernel signatures compiled, %d loaded from the cache, in %.1f s'
             % (compiled, loaded, time.perf_counter() - start))
    return EXIT_OK


def main(argv=None):
    return run_main('compile', add_arguments, body, sys.argv[1:] if argv is None else argv,
                    DESCRIPTION, kernels=False)


if __name__ == '__main__':
    sys.exit(main())
