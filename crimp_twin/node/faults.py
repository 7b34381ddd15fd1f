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
``~/inject_fault``: faults into the running twin, as a test bench would inject them.

The node's ``FaultInjection`` part.  The service (crimp_twin_interfaces/srv/InjectFault)
takes the faults of docs/faults.md in their text form, onsets from the call in model time, and
replaces the faults in effect (an empty list: healthy again).  It is refused unless the
read-only parameter ``faults_enabled`` is true: a tool in service must not be made to
fail by a stray call.  A bad request is refused with its reason and the node ticks on.
An accepted request goes into the node's bag (``record_bag``) on ``fault_truth``.
"""

from .action import load_interfaces
from .interface import SERVICE_QOS
from ..model.faults import check_set, FaultError, parse

DISABLED = ('faults are disabled on this node: start it with -p faults_enabled:=true (a '
            'test bench guards fault injection)')


def load_service():
    """Return the InjectFault service type of crimp_twin_interfaces, or None."""
    if load_interfaces() is None:    # (loads the type support libraries first)
        return None
    try:  # (a package of its own, built by colcon: optional, found where it is installed)
        from crimp_twin_interfaces.srv import InjectFault
    except ImportError:
        return None
    return InjectFault


class FaultInjection:
    """Serve ``~/inject_fault``: the faults go into the twin, which keeps them."""

    def __init__(self, node):
        self.node = node

    def make(self):
        """Create the service where crimp_twin_interfaces has it."""
        node = self.node
        srv = load_service()
        if srv is None:
            node.get_logger().warning('crimp_twin_interfaces has no InjectFault service: no '
                                      '~/inject_fault (rebuild it: make build)')
            return
        node.entities.append(node.create_service(
            srv, '~/inject_fault', node.locked(self.on_request), qos_profile=SERVICE_QOS))

    def on_request(self, request, response):
        node, twin = self.node, self.node.twin
        if not node.params.faults_enabled:
            response.accepted, response.message = False, DISABLED
        else:
            try:
                faults = check_set([parse(text) for text in request.faults])
                twin.inject_faults(faults)  # (and into the node's bag, if it records one)
            except FaultError as exc:
                response.accepted, response.message = False, str(exc)
            else:
                response.accepted = True
                response.message = ('injected at model time %.3f s: %s'
                                    % (twin.t, ' '.join(f.spec() for f in faults)
                                       or 'none (healthy)'))
        response.active = twin.injected_faults()
        # (rclpy refuses two severities from one call site: two calls)
        if response.accepted:
            node.get_logger().info('~/inject_fault: %s' % response.message)
        else:
            node.get_logger().warning('~/inject_fault refused: %s' % response.message)
        return response
