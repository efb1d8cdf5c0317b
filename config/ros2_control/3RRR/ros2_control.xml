<!-- <ros2_control> block of 3RRR: paste into a URDF, or let `pkm-dynamics urdf 3RRR` add it (option ros2-control). One effort command interface per actuator; mock_components/GenericSystem until a real hardware plugin is named. -->
<ros2_control name="3RRR" type="system">
  <hardware>
    <plugin>mock_components/GenericSystem</plugin>
  </hardware>
  <joint name="leg1_q1">
    <command_interface name="effort"/>
    <state_interface name="position"/>
    <state_interface name="velocity"/>
    <state_interface name="effort"/>
  </joint>
  <joint name="leg2_q1">
    <command_interface name="effort"/>
    <state_interface name="position"/>
    <state_interface name="velocity"/>
    <state_interface name="effort"/>
  </joint>
  <joint name="leg3_q1">
    <command_interface name="effort"/>
    <state_interface name="position"/>
    <state_interface name="velocity"/>
    <state_interface name="effort"/>
  </joint>
</ros2_control>
