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

"""``layout --namespace NS --out DIR``: the URDF, Foxglove and PlotJuggler views of a twin."""

import os

from .common import EXIT_OK, load_tool_args, run_main, UsageError
from .. import layouts
from ..files import atomic_write

DESCRIPTION = ('Write the views of the twin in a namespace into a folder: crimp_twin.urdf '
               '(frames under the frame_id of the node there), foxglove.json (3D panel with '
               'that URDF, pressures in gauge bar) and plotjuggler.xml (ROS2 Topic '
               'Subscriber), each atomically.')


def add_arguments(parser):
    parser.add_argument('--namespace', default='',
                        help="the twin's namespace, e.g. t1 (default: the root)")
    parser.add_argument('--frame-id', default=None, metavar='FRAME',
                        help="the node's frame_id parameter, if set (default: the namespace "
                             'without slashes, crimp_twin in the root namespace)')
    parser.add_argument('--out', required=True, metavar='DIR',
                        help='the folder for the three files (created if it does not exist)')
    parser.add_argument('--params', metavar='FILE',
                        help='tool parameter file (default: the packaged M18 file): joint '
                             'limits, inertials and the atmospheric pressure come from it')


def body(args):
    if os.path.lexists(args.out) and not os.path.isdir(args.out):
        raise UsageError('--out %s: exists and is not a folder' % args.out)
    try:
        files = layouts.render(load_tool_args(args), args.namespace, args.frame_id)
    except ValueError as exc:
        raise UsageError('--namespace: %s' % exc) from None
    try:  # (after the namespace is checked: a refused one leaves no folder behind)
        os.makedirs(args.out, exist_ok=True)
    except OSError as exc:
        raise UsageError('--out %s: cannot create (%s)' % (args.out, exc.strerror)) from None
    for path in layouts.write(args.out, files, atomic_write):
        print('wrote %s' % path)
    return EXIT_OK


def main(argv=None):
    return run_main('layout', add_arguments, body, argv, DESCRIPTION)
