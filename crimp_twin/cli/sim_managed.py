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

"""``sim_managed``: run the twin as a lifecycle node (``ros2 lifecycle set`` drives it)."""

import sys

from . import sim

DESCRIPTION = ('Run the crimper twin as the lifecycle node crimp_twin: it starts '
               'unconfigured; configure loads and compiles the model (and opens record_bag), '
               'activate starts stepping and publishing, deactivate holds the model, '
               'cleanup and shutdown close the bag. Parameters as for sim.')


def add_arguments(parser):
    """Add the options of ``sim``, with an example that drives the lifecycle."""
    sim.add_arguments(parser)
    parser.epilog = sim.EPILOG + ('; then: ros2 lifecycle set /tool1/crimp_twin configure, '
                                  'and ros2 lifecycle set /tool1/crimp_twin activate')


def main(argv=None):
    """Run the managed node until SIGINT or SIGTERM; exit status 0, or 2 for a bad parameter."""
    return sim.run('sim_managed', argv, DESCRIPTION, managed=True)


if __name__ == '__main__':
    sys.exit(main())
