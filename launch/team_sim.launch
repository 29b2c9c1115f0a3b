<!-- The simulated team on one machine: the real-time simulator with its firmware emulators on
     ptys, and three Omnids (omnid.launch, sim:=true) floating the PVC assembly.
       roslaunch omnid team_sim.launch [push_at:=12] [rviz:=true] -->
<launch>
  <!-- numpy's BLAS on one thread: its worker threads spin between the nodes' small solves, and
       on the robot's two-core PC they starve the link threads (team_monitor drew 60-77 % of a
       core for its 10 Hz statics) -->
  <env name="OPENBLAS_NUM_THREADS" value="1"/>
  <env name="OMP_NUM_THREADS" value="1"/>
  <arg name="scenario" default="pvc_float"/>
  <arg name="payload" default="payloads/pvc_pipes.yaml"/>
  <arg name="mode" default="float"/>
  <arg name="link_dir" default="/tmp/omnid"/>
  <arg name="push_at" default="-1"/>       <!-- s of sim time: the scripted human's move; < 0: none -->
  <arg name="kp_xy" default="8.0"/>        <!-- the scenario's recentering gains: the bases keep up with a walk -->
  <arg name="kd_xy" default="0.2"/>
  <arg name="rviz" default="false"/>
  <arg name="team" default="false"/>       <!-- team coupling on every robot (stop/team) -->
  <!-- robot_state_publisher for each robot's description (omnid urdf): off on this one PC by
       default: three more processes beside the simulator tipped a firmware watchdog under the
       load test's two CPU hogs (1 run in 4); each robot's own PC runs it (omnid.launch) -->
  <arg name="description" default="false"/>
  <!-- Hz, the bases' links: the team's seven processes share this one PC's two cores (on the
       robots each has its NUC), and the bases at 100 Hz drew a third of them -->
  <arg name="base_rate" default="50"/>
  <!-- each simulated robot's directory (config/robots/'s layout): robot.yaml, the serial
       numbers its emulated devices report, and calibration.yaml, fitted from its own simulated
       routine (omnid sim-calibrate): the emulated encoders carry the profile's mount offsets,
       as a real robot's do, and the nodes read them through what the routine measured -->
  <arg name="robots_dir" default="$(find omnid)/config/sim/paper_plant_robots"/>

  <include file="$(find omnid)/launch/sim.launch">
    <arg name="scenario" value="$(arg scenario)"/>
    <arg name="link_dir" value="$(arg link_dir)"/>
    <arg name="push_at" value="$(arg push_at)"/>
  </include>
  <include file="$(find omnid)/launch/omnid.launch">
    <arg name="robot" value="omnid1"/> <arg name="robots_dir" value="$(arg robots_dir)"/> <arg name="grasp" value="0"/>
    <arg name="sim" value="true"/> <arg name="link_dir" value="$(arg link_dir)"/>
    <arg name="payload" value="$(arg payload)"/> <arg name="mode" value="$(arg mode)"/>
    <arg name="kp_xy" value="$(arg kp_xy)"/> <arg name="kd_xy" value="$(arg kd_xy)"/> <arg name="output" value="log"/>
    <arg name="team" value="$(arg team)"/> <arg name="description" value="$(arg description)"/> <arg name="rt_priority" value="0"/> <arg name="base_rate" value="$(arg base_rate)"/>
  </include>
  <include file="$(find omnid)/launch/omnid.launch">
    <arg name="robot" value="omnid2"/> <arg name="robots_dir" value="$(arg robots_dir)"/> <arg name="grasp" value="1"/>
    <arg name="sim" value="true"/> <arg name="link_dir" value="$(arg link_dir)"/>
    <arg name="payload" value="$(arg payload)"/> <arg name="mode" value="$(arg mode)"/>
    <arg name="kp_xy" value="$(arg kp_xy)"/> <arg name="kd_xy" value="$(arg kd_xy)"/> <arg name="output" value="log"/>
    <arg name="team" value="$(arg team)"/> <arg name="description" value="$(arg description)"/> <arg name="rt_priority" value="0"/> <arg name="base_rate" value="$(arg base_rate)"/>
  </include>
  <include file="$(find omnid)/launch/omnid.launch">
    <arg name="robot" value="omnid3"/> <arg name="robots_dir" value="$(arg robots_dir)"/> <arg name="grasp" value="2"/>
    <arg name="sim" value="true"/> <arg name="link_dir" value="$(arg link_dir)"/>
    <arg name="payload" value="$(arg payload)"/> <arg name="mode" value="$(arg mode)"/>
    <arg name="kp_xy" value="$(arg kp_xy)"/> <arg name="kd_xy" value="$(arg kd_xy)"/> <arg name="output" value="log"/>
    <arg name="team" value="$(arg team)"/> <arg name="description" value="$(arg description)"/> <arg name="rt_priority" value="0"/> <arg name="base_rate" value="$(arg base_rate)"/>
  </include>
  <node pkg="omnid" type="team_monitor" name="team_monitor" output="log">
    <rosparam command="load" file="$(find omnid)/config/omnid.yaml"/>
    <param name="payload" value="$(arg payload)"/>
  </node>
  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find omnid)/config/omnid.rviz"/>
</launch>
