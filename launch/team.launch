<!-- One robot of a real team, on its own PC: its omnid.launch with team coupling on (a stop
     propagates on /team/stop, a lost /team/heartbeat holds the arm, and the float modes are
     refused until the heartbeat has been heard); on one PC of the team (monitor:=true) also
     team_monitor, the source of /team/heartbeat and the team's view, and with world_frames:=true
     the world -> <robot>/odom frames from the team file's start poses (false: an external
     localisation, or the simulator, publishes them).
       on every robot's NUC:  roslaunch omnid team.launch robot:=omnid2 grasp:=1
       and on one of them:    roslaunch omnid team.launch robot:=omnid1 grasp:=0 monitor:=true
     (ROS_MASTER_URI: the team's one master; ROS_IP: this NUC's address).  The grasp is this
     robot's in the team file (roslaunch cannot read it there; team_monitor checks the file). -->
<launch>
  <arg name="robot" default="omnid1"/>  <!-- this PC's robot (its namespace, config/robots/<robot>/) -->
  <arg name="grasp" default="0"/>       <!-- its grasp in the payload file (the team file's) -->
  <arg name="team_file" default="teams/pvc_team.yaml"/>  <!-- config-relative or absolute -->
  <arg name="payload" default="payloads/pvc_pipes.yaml"/>
  <arg name="mode" default="float"/>        <!-- asked for once the heartbeat is heard -->
  <arg name="monitor" default="false"/>     <!-- this PC runs team_monitor -->
  <arg name="world_frames" default="true"/> <!-- team_monitor publishes world -> <robot>/odom -->
  <arg name="machine" default=""/>          <!-- a <machine> name to run the robot's nodes on ('' here) -->
  <arg name="sim" default="false"/>
  <arg name="link_dir" default="/tmp/omnid"/>
  <arg name="robots_dir" default="$(find omnid)/config/robots"/>
  <arg name="record" default=""/>
  <arg name="output" default="screen"/>
  <arg name="rt_priority" default="10"/>
  <arg name="kp_xy" default="1.5"/>
  <arg name="kd_xy" default="0.1"/>

  <include file="$(find omnid)/launch/omnid.launch">
    <arg name="robot" value="$(arg robot)"/> <arg name="grasp" value="$(arg grasp)"/>
    <arg name="payload" value="$(arg payload)"/> <arg name="mode" value="$(arg mode)"/>
    <arg name="team" value="true"/> <arg name="machine" value="$(arg machine)"/>
    <arg name="sim" value="$(arg sim)"/> <arg name="link_dir" value="$(arg link_dir)"/>
    <arg name="robots_dir" value="$(arg robots_dir)"/> <arg name="record" value="$(arg record)"/>
    <arg name="output" value="$(arg output)"/> <arg name="rt_priority" value="$(arg rt_priority)"/>
    <arg name="kp_xy" value="$(arg kp_xy)"/> <arg name="kd_xy" value="$(arg kd_xy)"/>
  </include>
  <node if="$(arg monitor)" pkg="omnid" type="team_monitor" name="team_monitor"
        output="$(arg output)">
    <rosparam command="load" file="$(find omnid)/config/omnid.yaml"/>
    <param name="team_file" value="$(arg team_file)"/>
    <param name="payload" value="$(arg payload)"/>
    <param name="world_frames" value="$(arg world_frames)"/>
  </node>
</launch>
