<?xml version="1.0"?>
<!-- A minimal kinematic model of the crimper for robot_state_publisher, Foxglove and RViz:
     the tool body (link crimp_twin, the node's frame_id in the root namespace), the ram on
     its prismatic joint `ram` (0 to about the stroke, cylinder.stroke_m),
     and the motor rotor on its continuous joint `motor`. The joint names are those of the
     node's joint_states topic. Geometry is indicative only (the twin is lumped). -->
<robot name="crimp_twin">
  <link name="crimp_twin">
    <visual>
      <origin xyz="-0.15 0 0" rpy="0 0 0"/>
      <geometry><box size="0.30 0.07 0.09"/></geometry>
    </visual>
  </link>
  <link name="ram_link">
    <visual>
      <origin xyz="0.01 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.02" length="0.02"/></geometry>
    </visual>
  </link>
  <link name="motor_link">
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.015" length="0.04"/></geometry>
    </visual>
  </link>
  <joint name="ram" type="prismatic">
    <parent link="crimp_twin"/>
    <child link="ram_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.0" upper="0.038" effort="120000" velocity="0.05"/>
  </joint>
  <joint name="motor" type="continuous">
    <parent link="crimp_twin"/>
    <child link="motor_link"/>
    <origin xyz="-0.25 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
  </joint>
</robot>
