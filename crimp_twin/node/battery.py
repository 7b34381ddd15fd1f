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
The node on a pack (``battery_source: pack``): its heat, temperatures and battery swap.

A mixin of ``SimNode`` around ``heat.PackHeat``: each tick moves the temperatures and adds
them to the outputs (BatteryState's temperature and cell_temperature[], the
``winding_temperature`` and ``oil_temperature`` topics, sensor_msgs/Temperature in degC,
stamped as the streams); a press sets the tool at the temperatures then; ``~/swap_battery``
(std_srvs/Trigger) puts in a pack at ``swap_battery_soc`` and
``swap_battery_temperature_c`` (by default a full pack at 25 degC).  Trigger and two
parameters rather than a new service type: the request needs no interface package (the
node runs without crimp_twin_interfaces) and ``ros2 service call`` / ``ros2 param set``
reach it as they are.
"""

from sensor_msgs.msg import Temperature

from .interface import STREAM_QOS
from .. import streams
from ..model.params import ParamError

TEMPERATURE_TOPICS = streams.TEMPERATURES


class BatteryMixin:
    """Step the heat with the model; publish the temperatures; swap the pack on request."""

    def _make_temperature_publishers(self, qos=STREAM_QOS):
        self._temperatures = []
        if getattr(self, 'heat', None) is None:
            return
        for topic, key in TEMPERATURE_TOPICS:
            msg = Temperature()
            msg.header.frame_id = self.frame_id
            msg.variance = 0.0  # (a model's, not a sensor's)
            self._temperatures.append((self._publisher(Temperature, topic, qos), msg, key))

    def _pack_tick(self, out):
        """Move the temperatures to the outputs' time; add them to ``out``."""
        heat = self.heat
        heat.advance(self.stepper, out)
        out.update(heat.fields())

    def _publish_temperatures(self, out):
        if not self._temperatures:
            return
        sec, nsec = divmod(int(self.model_clock.clock_ns(out['t'])), 1_000_000_000)
        for publisher, msg, key in self._temperatures:
            msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nsec
            msg.temperature = out[key]
            publisher.publish(msg)

    def _pack_press(self):
        """Set the tool at the temperatures of a crimp starting now."""
        held = self.heat.press(self.stepper)
        if held is not None:
            self.get_logger().warning('crimp at the last valid temperatures: %s' % held,
                                      throttle_duration_sec=5.0)

    def _on_swap_battery(self, request, response):
        out = self.stepper.outputs()
        if out['trigger'] or out['motor_on']:
            response.success = False
            response.message = 'refused: the trigger is held (swap the pack between crimps)'
            return response
        soc = float(self.get_parameter('swap_battery_soc').value)
        t_c = float(self.get_parameter('swap_battery_temperature_c').value)
        try:
            self.heat.swap(self.stepper, soc, t_c)
        except ParamError as exc:
            response.success, response.message = False, 'refused: %s' % exc
            return response
        response.success = True
        response.message = ('pack swapped at model time %.3f s: state of charge %.3f, '
                            '%.1f degC' % (self.stepper.t, soc, t_c))
        self.get_logger().info(response.message)
        return response

    def pack_diagnostic_values(self):
        """Return the pack's and the heat's diagnostics (empty without a pack)."""
        if getattr(self, 'heat', None) is None or self.stepper is None:
            return {}
        f = self.heat.fields()
        charge = self.stepper.pack_outputs()
        return {'battery_soc': charge['battery_charge_ah'] / charge['battery_capacity_ah'],
                'battery_charge_ah': charge['battery_charge_ah'],
                'winding_temperature_c': f['winding_temperature_c'],
                'housing_temperature_c': f['housing_temperature_c'],
                'oil_temperature_c': f['oil_temperature_c'],
                'cell_temperature_max_c': max(f['cell_temperature_c']),
                'ambient_temperature_c': self.heat.ambient_c}


__all__ = ['BatteryMixin', 'TEMPERATURE_TOPICS']
