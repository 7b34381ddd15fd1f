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
``sim_managed``: the crimper twin as a lifecycle (managed) node.

The same parameters, topics and service as ``sim``, taken through the lifecycle states:

* create: the parameters are declared and checked, the tool file is read;
* configure: ``tool_state`` LOADING (and diagnostics saying so); the bag (``record_bag``)
  is opened, the model loaded (compiled if the cache holds none for this machine), the
  topics, subscriptions and ``~/reset`` created; ``tool_state`` INACTIVE;
* activate: the model steps and the streams are published;
* deactivate: the timers stop, the model holds its state (inputs wait for the next
  activation, which carries on from the held model time);
* cleanup, shutdown, error: the bag is closed under its name, the model and interfaces go.
"""

from lifecycle_msgs.srv import ChangeState, GetAvailableStates, GetAvailableTransitions, GetState
from rclpy.lifecycle import LifecycleNode, TransitionCallbackReturn

from .interface import SERVICE_QOS
from .parameters import NODE_OPTIONS, override_errors, ros_arguments
from .sim_node import NODE_NAME, SimNode
from ..model.params import ParamError
from ..twin import realtime

SUCCESS = TransitionCallbackReturn.SUCCESS
FAILURE = TransitionCallbackReturn.FAILURE
# rcl_lifecycle creates its five services with rmw's default request queue of 10, so a
# burst of 40 transition requests had 30 go unanswered.  The node creates them itself,
# with the deep queue of ~/reset, around rclpy's own handlers (LifecycleNodeMixin's, by
# their mangled names); where those are missing (another rclpy), rcl's services stay.
_MIXIN = '_LifecycleNodeMixin__on_'
LIFECYCLE_SERVICES = (('change_state', ChangeState), ('get_state', GetState),
                      ('get_available_states', GetAvailableStates),
                      ('get_available_transitions', GetAvailableTransitions),
                      ('get_transition_graph', GetAvailableTransitions))


class ManagedSimNode(SimNode, LifecycleNode):
    """The twin with lifecycle transitions: configure, activate, deactivate, cleanup."""

    def __init__(self, node_name=NODE_NAME, **kwargs):
        own = all(hasattr(LifecycleNode, _MIXIN + name) for name, _ in LIFECYCLE_SERVICES)
        self._ros_arguments = ros_arguments(kwargs)  # its parameter files
        with override_errors():
            LifecycleNode.__init__(self, node_name, enable_communication_interface=not own,
                                   **NODE_OPTIONS, **kwargs)
        if own:
            for name, srv_type in LIFECYCLE_SERVICES:
                self.create_service(srv_type, '~/' + name, getattr(self, _MIXIN + name),
                                    qos_profile=SERVICE_QOS)
        try:
            self._make_parts()
        except BaseException:
            self.destroy_node()
            raise

    def on_configure(self, state):
        try:
            self._configure()
        except ParamError as exc:  # a bad record_bag, say: back to unconfigured
            self.get_logger().error('configure failed: %s' % exc)
            self._cleanup()
            return FAILURE
        # loaded, not stepping: INACTIVE replaces the latched LOADING until activate
        self.streams.say(realtime.INACTIVE)
        return SUCCESS

    def on_activate(self, state):
        self._activate()
        return super().on_activate(state)

    def on_deactivate(self, state):
        self._deactivate()
        self.get_logger().info('inactive: model held at %.3f s' % self.twin.t)
        return super().on_deactivate(state)

    def on_cleanup(self, state):
        self._cleanup()
        return SUCCESS

    def on_shutdown(self, state):
        self._cleanup()
        return SUCCESS

    def on_error(self, state):
        self._cleanup()
        return SUCCESS
