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
The rclpy shell of the twin: the ``crimp_twin`` node (``sim``) and its helpers.

``sim_node.SimNode`` wires ROS to the ROS-free ``crimp_twin.twin.Twin`` and composes its
parts, one module each: ``parameters``, ``recording``, ``publishing``, ``inputs``,
``tick`` (with the tick thread, ``ticker``), ``diagnostics``, ``action``, ``faults``,
``battery`` and ``loading``; ``managed`` is the lifecycle node, ``interface`` the names and
QoS profiles the parts and the clients share, ``convert`` and ``serialized`` the message
conversions, ``settings`` the parameters' checks (plain Python), ``clock_guard`` the
``/clock`` guard.  Clients: ``live`` (``validate --live``), ``monitor_node`` and
``monitor_replay`` (the live monitor).
"""
