<!-- One Omnid: its Delta node and its base node, in the robot's namespace.
     On a robot's NUC:   roslaunch omnid omnid.launch robot:=omnid1 payload:=payloads/pvc_pipes.yaml grasp:=0
     (with ROS_MASTER_URI pointing at the team's master and ROS_IP at this NUC's address).
     In the simulator:   sim:=true names the emulators' ports under link_dir (team_sim.launch). -->
<launch>
  <!-- numpy's BLAS on one thread: its worker threads spin between the nodes' small solves, and
       on the robot's two-core PC they starve the link threads (team_monitor drew 60-77 % of a
       core for its 10 Hz statics) -->
  <env name="OPENBLAS_NUM_THREADS" value="1"/>
  <env name="OMP_NUM_THREADS" value="1"/>
  <arg name="robot" default="omnid1"/>
  <arg name="sim" default="false"/>
  <arg name="link_dir" default="/tmp/omnid"/>
  <!-- the udev rule in config/udev/99-omnid.rules gives each adapter a stable name -->
  <arg name="delta_port" default="$(eval (arg('link_dir') + '/' + arg('robot') + '/delta') if arg('sim') else '/dev/omnid_delta')"/>
  <arg name="base_port" default="$(eval (arg('link_dir') + '/' + arg('robot') + '/base') if arg('sim') else '/dev/omnid_base')"/>
  <arg name="config" default="$(find omnid)/config/omnid.yaml"/>
  <!-- each robot's own files (config/robots/README.md): robot.yaml, its devices' serial numbers
       and any value of its own, loaded over config; calibration.yaml, what omnid calibrate
       robot measured on its Delta.  A lab keeps them outside the install space:
       robots_dir:=$HOME/omnid_robots -->
  <arg name="robots_dir" default="$(find omnid)/config/robots"/>
  <arg name="robot_dir" default="$(arg robots_dir)/$(arg robot)"/>
  <!-- without a calibration every torque mode is refused on a real port (an emulator's pty is
       exempt); true allows them on the nominal zeros, with a WARN, for bench testing -->
  <arg name="allow_uncalibrated" default="false"/>
  <arg name="calibration" default=""/>     <!-- a calibration file over robot_dir's calibration.yaml; '' for that one -->
  <arg name="payload" default=""/>         <!-- a payload file (config-relative or absolute); '' for none -->
  <arg name="grasp" default="0"/>          <!-- this robot's grasp in the payload file -->
  <arg name="mode" default="hold"/>        <!-- asked for once the link is up -->
  <arg name="base_source" default="recenter"/>  <!-- recenter, cmd_vel, trajectory or stop -->
  <arg name="kp_xy" default="1.5"/>        <!-- 1/s, recentering gain (config/omnid.yaml's default) -->
  <arg name="kd_xy" default="0.1"/>        <!-- s -->
  <arg name="rate" default="100"/>         <!-- Hz, the Delta's link (the paper's whole-arm loop) -->
  <arg name="base_rate" default="$(arg rate)"/>  <!-- Hz, the base's link -->
  <arg name="output" default="screen"/>    <!-- the nodes' output: screen or log -->
  <arg name="required" default="false"/>   <!-- true: a driver that dies ends the launch -->
  <arg name="team" default="false"/>       <!-- team coupling: stops propagate, the team heartbeat is watched -->
  <!-- SCHED_FIFO priority of the link threads (where the user may: root, or rtprio in
       limits.conf); 0 for none.  The simulated team runs with 0: on one PC the FIFO threads of
       six links would preempt the simulator, which stands in for the hardware -->
  <arg name="rt_priority" default="10"/>
  <!-- record:=PREFIX records what omnid replay, calibrate, plot and report read of this robot
       (omnid.bag.topics.TO_RECORD) to PREFIX_<date>.bag with rosbag record (resolved names:
       rosbag keeps a relative name as given, and the tools look for /<robot>/...) -->
  <arg name="record" default=""/>
  <!-- the robot description (omnid urdf, from the robot's parameters) drawn by
       robot_state_publisher from joint_states: base, wheels, the Delta's base and proximal
       links, the platform, the gimbal; false: delta_node publishes its frames itself -->
  <arg name="description" default="true"/>
  <!-- machine:=NAME runs the nodes on a <machine> declared by the including launch ('': here) -->
  <arg name="machine" default=""/>

  <group ns="$(arg robot)">
    <node pkg="omnid" type="delta_node" name="delta_node" output="$(arg output)" required="$(arg required)" machine="$(arg machine)">
      <rosparam command="load" file="$(arg config)"/>
      <rosparam command="load" file="$(arg robot_dir)/robot.yaml"/>
      <rosparam if="$(eval arg('calibration') != '')" command="load" file="$(arg calibration)" ns="calibration"/>
      <param name="robot" value="$(arg robot)"/>
      <param name="robot_dir" value="$(arg robot_dir)"/>
      <param name="port" value="$(arg delta_port)"/>
      <param name="payload" value="$(arg payload)"/>
      <param name="grasp" value="$(arg grasp)"/>
      <param name="mode" value="$(arg mode)"/>
      <param name="rate" value="$(arg rate)"/>
      <param name="stop/team" value="$(arg team)"/>
      <param name="rt_priority" value="$(arg rt_priority)"/>
      <param name="allow_uncalibrated" value="$(arg allow_uncalibrated)"/>
      <param name="publish_tf" value="$(eval not arg('description'))"/>
    </node>
    <param if="$(arg description)" name="robot_description"
           command="rosrun omnid omnid urdf --robot $(arg robot) --config $(arg config) --robot-dir $(arg robot_dir)"/>
    <node if="$(arg description)" pkg="robot_state_publisher" type="robot_state_publisher"
          name="robot_state_publisher" output="$(arg output)" machine="$(arg machine)">
      <param name="publish_frequency" value="20.0"/>  <!-- Hz: as delta_node's own TF was -->
    </node>
    <node pkg="omnid" type="base_node" name="base_node" output="$(arg output)" required="$(arg required)" machine="$(arg machine)">
      <rosparam command="load" file="$(arg config)"/>
      <rosparam command="load" file="$(arg robot_dir)/robot.yaml"/>
      <param name="robot_dir" value="$(arg robot_dir)"/>
      <param name="recenter/kp_xy" value="$(arg kp_xy)"/>
      <param name="recenter/kd_xy" value="$(arg kd_xy)"/>
      <param name="robot" value="$(arg robot)"/>
      <param name="port" value="$(arg base_port)"/>
      <param name="source" value="$(arg base_source)"/>
      <param name="rate" value="$(arg base_rate)"/>
      <param name="rt_priority" value="$(arg rt_priority)"/>
    </node>
    <node if="$(eval arg('record') != '')" pkg="rosbag" type="record" name="record"
          output="$(arg output)"
          args="-o $(arg record) /$(arg robot)/delta/raw /$(arg robot)/delta/command /$(arg robot)/delta/link /$(arg robot)/delta/mode_request /$(arg robot)/delta/snapshot /$(arg robot)/delta/input /$(arg robot)/delta/gains /$(arg robot)/delta/calibration /$(arg robot)/delta/state /$(arg robot)/base/tick /$(arg robot)/base/snapshot /$(arg robot)/base/gains /$(arg robot)/base/cmd_vel /$(arg robot)/odom /$(arg robot)/delta_node/config /$(arg robot)/base_node/config /$(arg robot)/safety"/>
  </group>
</launch>
