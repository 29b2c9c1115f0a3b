<launch>
  <!-- Validate one robot's parameter file and publish its derived properties under
       /<robot_namespace>/robot_params/derived. -->
  <arg name="robot_namespace" default="omnid1"/>
  <arg name="config" default="$(find omnid)/config/omnid.yaml"/>
  <group ns="$(arg robot_namespace)">
    <node pkg="omnid" type="robot_params" name="robot_params" output="screen" required="true">
      <rosparam command="load" file="$(arg config)"/>
    </node>
  </group>
</launch>
