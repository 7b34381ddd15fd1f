<?xml version='1.0' encoding='UTF-8'?>
<!-- PlotJuggler layout for the crimp_twin node (live: ROS2 Topic Subscriber; or a bag):
     pressures, ram, motor current and battery voltage, energy, tool state. Curve names are
     TOPIC/FIELD as PlotJuggler's ROS 2 parser names them; JointState arrays by joint name. -->
<root>
 <tabbed_widget name="Main Window" parent="main_window">
  <Tab tab_name="crimp_twin" containers="1">
   <Container>
    <DockSplitter orientation="-" count="4" sizes="0.25;0.25;0.25;0.25">
     <DockArea name="pressures">
      <plot mode="TimeSeries" style="Lines" flip_x="false" flip_y="false">
       <range left="0" right="1" top="1" bottom="0"/>
       <limitY/>
       <curve name="/pump_pressure/fluid_pressure" color="#1f77b4"/>
       <curve name="/cylinder_pressure/fluid_pressure" color="#d62728"/>
       <curve name="/pressure_sensor/fluid_pressure" color="#2ca02c"/>
      </plot>
     </DockArea>
     <DockArea name="ram">
      <plot mode="TimeSeries" style="Lines" flip_x="false" flip_y="false">
       <range left="0" right="1" top="1" bottom="0"/>
       <limitY/>
       <curve name="/ram/ram/position" color="#9467bd"/>
      </plot>
     </DockArea>
     <DockArea name="current and voltage">
      <plot mode="TimeSeries" style="Lines" flip_x="false" flip_y="false">
       <range left="0" right="1" top="1" bottom="0"/>
       <limitY/>
       <curve name="/motor_current/data" color="#ff7f0e"/>
       <curve name="/battery/voltage" color="#17becf"/>
      </plot>
     </DockArea>
     <DockArea name="energy and state">
      <plot mode="TimeSeries" style="Lines" flip_x="false" flip_y="false">
       <range left="0" right="1" top="1" bottom="0"/>
       <limitY/>
       <curve name="/energy/data" color="#8c564b"/>
      </plot>
     </DockArea>
    </DockSplitter>
   </Container>
  </Tab>
  <currentTabIndex index="0"/>
 </tabbed_widget>
 <use_relative_time_offset enabled="1"/>
 <Plugins>
  <plugin ID="DataStreamer 1"/>
  <plugin ID="ROS2 Topic Subscriber">
   <use_header_stamp value="true"/>
   <discard_large_arrays value="true"/>
   <max_array_size value="100"/>
   <boolean_strings_to_number value="true"/>
   <remove_suffix_from_strings value="true"/>
   <selected_topics value="/pump_pressure;/cylinder_pressure;/pressure_sensor;/ram;/motor_current;/battery;/energy;/tool_state"/>
  </plugin>
 </Plugins>
 <previouslyLoaded_Streamer name="ROS2 Topic Subscriber"/>
</root>
