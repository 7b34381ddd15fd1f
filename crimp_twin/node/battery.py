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
The node on a pack (``battery_source: pack``): ``~/swap_battery``.

The heat and temperatures are the twin's (``twin.heat``), their topics the streams'
(``publishing``).  ``~/swap_battery`` (std_srvs/Trigger) puts in a pack at
``swap_battery_soc`` and ``swap_battery_temperature_c`` (by default a full pack at
25 degC).  Trigger and two parameters rather than a new service type: the request needs
no interface package (the node runs without crimp_twin_interfaces) and
``ros2 service call`` / ``ros2 param set`` reach it as they are.
"""

from std_srvs.srv import Trigger

from .interface import SERVICE_QOS
from ..model.params import ParamError


class BatterySwap:
    """Serve ``~/swap_battery`` on a node with a pack."""

    def __init__(self, node):
        self.node = node

    def make(self):
        """Create the service where the twin has a pack."""
        node = self.node
        if node.twin.heat is not None:
            node.entities.append(node.create_service(
                Trigger, '~/swap_battery', node.locked(self.on_request),
                qos_profile=SERVICE_QOS))

    def on_request(self, request, response):
        node = self.node
        soc = float(node.get_parameter('swap_battery_soc').value)
        t_c = float(node.get_parameter('swap_battery_temperature_c').value)
        try:
            refused = node.twin.swap_battery(soc, t_c)
        except ParamError as exc:
            refused = str(exc)
        if refused is not None:
            response.success, response.message = False, 'refused: %s' % refused
            return response
        response.success = True
        response.message = ('pack swapped at model time %.3f s: state of charge %.3f, '
                            '%.1f degC' % (node.twin.t, soc, t_c))
        node.get_logger().info(response.message)
        return response


__all__ = ['BatterySwap']
