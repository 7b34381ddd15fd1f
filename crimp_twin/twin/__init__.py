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
The twin without ROS: ``Twin`` (core), the pacing helpers (realtime) and the pack's heat.

Above the model (and beside the bag and monitor layers), below the node and the CLIs: no
rclpy, no message types.  The node (``crimp_twin.node``) is a shell that wires ROS to it.
"""

from .core import OwnedLock, Twin, TwinError
from ..streams import ToolState

__all__ = ['OwnedLock', 'ToolState', 'Twin', 'TwinError']
