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
Condition monitoring: the twin follows one tool crimp after crimp (docs/monitor.md).

Free of ROS: ``crimps`` cuts crimps out of a recording and judges each, ``estimator``
carries the wear state, ``diagnosis`` names the failing part, ``core.Monitor`` composes
them, ``report`` writes what a person reads.  The offline shell is ``cli/monitor.py``;
the live node ``node/monitor_node.py``.
"""
