<!-- The team simulator alone: its firmware emulators on ptys under link_dir, for drivers started
     elsewhere (team_sim.launch on one machine, or omnid.launch sim:=true per robot).
       roslaunch omnid sim.launch [scenario:=pvc_float] [push_at:=12] -->
<launch>
  <!-- numpy's BLAS on one thread: its worker threads spin between the nodes' small solves, and
       on the robot's two-core PC they starve the link threads (team_monitor drew 60-77 % of a
       core for its 10 Hz statics) -->
  <env name="OPENBLAS_NUM_THREADS" value="1"/>
  <env name="OMP_NUM_THREADS" value="1"/>
  <arg name="scenario" default="pvc_float"/>
  <arg name="link_dir" default="/tmp/omnid"/>
  <arg name="push_at" default="-1"/>       <!-- s of sim time: the scripted human's move; < 0: none -->
  <arg name="output" default="log"/>
  <!-- the simulator at the drivers' priority (it stands in for the robots' microcontrollers, which
       no host load delays: niced below the drivers, a busy spell put it behind the wall clock);
       required: without it the drivers talk to nothing, so the launch ends -->
  <node pkg="omnid" type="sim_node" name="sim_node" output="$(arg output)" required="true">
    <param name="scenario" value="$(arg scenario)"/>
    <param name="link_dir" value="$(arg link_dir)"/>
    <param name="push_at" value="$(arg push_at)"/>
  </node>
</launch>
