<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>cable_transport_tools</name>
  <version>0.1.0</version>
  <description>Record every topic to MCAP, repair truncated recordings, inspect (ct_info) and replay (ct_play) them, export them to CSV/Parquet (ct_export), watch the graph or a recording in Foxglove (ct_foxglove), report/plot/animate/compare runs, open-loop regression of the controllers (ct_regress), run the demo (also flown from the keyboard or a joystick).</description>
  <maintainer email="dev@cable-transport.invalid">cable_transport developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>cable_transport</exec_depend>
  <exec_depend>cable_transport_ros</exec_depend>
  <exec_depend>cable_transport_msgs</exec_depend>
  <exec_depend>controller_node</exec_depend>
  <exec_depend>sim_node</exec_depend>
  <exec_depend>teleop_node</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
