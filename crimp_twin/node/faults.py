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

A mixin of ``SimNode``.  The service (crimp_twin_interfaces/srv/InjectFault) takes the
faults of docs/faults.md in their text form, onsets from the call in model time, and
replaces the faults in effect (an empty list: healthy again).  It is refused unless the
read-only parameter ``faults_enabled`` is true: a tool in service must not be made to
fail by a stray call.  A bad request is refused with its reason and the node ticks on.
An accepted request goes into the node's bag (``record_bag``) on ``fault_truth``.
"""

from .interface import SERVICE_QOS
from ..model.faults import check_set, FaultError, parse

DISABLED = ('faults are disabled on this node: start it with -p faults_enabled:=true (a '
            'test bench guards fault injection)')


def load_service():
    """Return the InjectFault service type of crimp_twin_interfaces, or None."""
    from .action import load_interfaces
    if load_interfaces() is None:    # (loads the type support libraries first)
        return None
    try:
        from crimp_twin_interfaces.srv import InjectFault
    except ImportError:
        return None
    return InjectFault


class FaultInjectionMixin:
    """Serve ``~/inject_fault`` and keep the faults in effect for the diagnostics."""

    def _make_fault_service(self):
        """Create the service where crimp_twin_interfaces has it."""
        srv = load_service()
        if srv is None:
            self.get_logger().warning('crimp_twin_interfaces has no InjectFault service: no '
                                      '~/inject_fault (rebuild it: make build)')
            return
        self._entities.append(self.create_service(
            srv, '~/inject_fault', self._locked(self._on_inject_fault),
            qos_profile=SERVICE_QOS))

    def injected_faults(self):
        """Return the faults in effect, each as its spec."""
        return [f['spec'] for f in self.stepper.active_faults()['faults']]

    def _on_inject_fault(self, request, response):
        if not self.faults_enabled:
            response.accepted, response.message = False, DISABLED
        else:
            try:
                faults = check_set([parse(text) for text in request.faults])
                self.stepper.inject_faults(faults)
            except FaultError as exc:
                response.accepted, response.message = False, str(exc)
            else:
                response.accepted = True
                # the ground truth into the node's bag, if it records one
                self._record('write_fault_truth', self.stepper.t, self.stepper.active_faults())
                response.message = ('injected at model time %.3f s: %s'
                                    % (self.stepper.t, ' '.join(f.spec() for f in faults)
                                       or 'none (healthy)'))
        response.active = self.injected_faults()
        # (rclpy refuses two severities from one call site: two calls)
        if response.accepted:
            self.get_logger().info('~/inject_fault: %s' % response.message)
        else:
            self.get_logger().warning('~/inject_fault refused: %s' % response.message)
        return response
