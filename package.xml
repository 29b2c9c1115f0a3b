<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>omnid</name>
  <version>0.1.0</version>
  <description>
    Robot software for the Omnid mocobots: mecanum-base mobile collaborative robots with a
    series-elastic Delta arm and a passive gimbal wrist that carry payloads together with people.
    Kinematics, statics, stiffness and manipulability of the paper's robot model, RS-485 drivers
    and controllers.
  </description>
  <maintainer email="omnid-dev@example.org">omnid developers</maintainer>
  <license>BSD-3-Clause</license>
  <url type="website">https://tinyurl.com/omnids</url>

  <buildtool_depend>catkin</buildtool_depend>
  <buildtool_depend condition="$ROS_PYTHON_VERSION == 3">python3-setuptools</buildtool_depend>

  <build_depend>message_generation</build_depend>
  <depend>dynamic_reconfigure</depend>
  <build_depend>std_msgs</build_depend>
  <build_export_depend>std_msgs</build_export_depend>
  <build_depend>diagnostic_msgs</build_depend>  <!-- SafetyState's values -->
  <build_export_depend>diagnostic_msgs</build_export_depend>

  <exec_depend>message_runtime</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>rosbag</exec_depend>  <!-- the live payload calibration records its bag -->
  <!-- replay, calibrate, plot, report and sim's bags read and write with rosbags -->
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>tf2_ros</exec_depend>
  <exec_depend>robot_state_publisher</exec_depend>  <!-- draws omnid urdf from joint_states -->
  <exec_depend>rosbash</exec_depend>  <!-- omnid.launch's robot_description: rosrun omnid omnid urdf -->
  <exec_depend>visualization_msgs</exec_depend>
  <!-- rviz is not a run dependency: a robot's PC runs no display.  team_sim.launch rviz:=true
       and make rviz-shot use it where it is installed; the tests need it (below) -->
  <exec_depend>python3-serial</exec_depend>
  <exec_depend>python3-rospkg</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>roslaunch</test_depend>
  <test_depend>rostest</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <!-- the hog test and the screenshot's: rviz drawing the team under Xvfb, ImageMagick's import -->
  <test_depend>rviz</test_depend>
  <test_depend>xvfb</test_depend>
  <test_depend>imagemagick</test_depend>
  <!-- firmware/: the C device library's Cortex-M4 build (make -C firmware cross) -->
  <test_depend>gcc-arm-none-eabi</test_depend>

  <export>
  </export>
</package>
