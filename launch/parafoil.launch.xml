<?xml version="1.0"?>
<!--
  opening_node and, unless record:=false, the recorder, in one namespace; with live:=true also
  live_view (the topics live on Foxglove's WebSocket protocol at ws://127.0.0.1:8765):
    ros2 launch parafoil_sim parafoil.launch.xml
    ros2 launch parafoil_sim parafoil.launch.xml namespace:=/drop2 record:=false
    ros2 launch parafoil_sim parafoil.launch.xml live:=true
    ros2 launch parafoil_sim parafoil.launch.xml guidance:=true target_latitude_deg:=47.399 \
        target_longitude_deg:=8.548
    ros2 launch parafoil_sim parafoil.launch.xml params_file:=/path/to/my_case.yaml
  Then start a drop with the deploy executable (README, "Launch file").
  Needs ros2launch (a ROS 2 install); it is checked against a colcon build by
  test/test_ament_layout.py, not run there (no launch package on PyPI).
-->
<launch>
  <arg name="namespace" default="/parafoil"
       description="namespace of the node, the recorder and live_view (topics are relative)"/>
  <arg name="params_file" default="$(find-pkg-share parafoil_sim)/config/opening_node.yaml"
       description="parameters of opening_node (model inputs and node settings)"/>
  <arg name="record" default="true"
       description="also start the recorder (MCAP files under logs/ of the working directory)"/>
  <arg name="live" default="false"
       description="also start live_view (Foxglove WebSocket at ws://127.0.0.1:8765, localhost)"/>
  <arg name="guidance" default="false"
       description="also start homing_guidance, the reference guidance node (brake_command)"/>
  <arg name="target_latitude_deg" default="47.397742"
       description="homing_guidance's target latitude, deg"/>
  <arg name="target_longitude_deg" default="8.545594"
       description="homing_guidance's target longitude, deg"/>

  <node pkg="parafoil_sim" exec="opening_node" namespace="$(var namespace)" output="screen">
    <param from="$(var params_file)"/>
  </node>
  <node pkg="parafoil_sim" exec="recorder" namespace="$(var namespace)" output="screen"
        if="$(var record)">
    <param from="$(find-pkg-share parafoil_sim)/config/recorder.yaml"/>
  </node>
  <node pkg="parafoil_sim" exec="live_view" namespace="$(var namespace)" output="screen"
        if="$(var live)"/>
  <node pkg="parafoil_sim" exec="homing_guidance" namespace="$(var namespace)" output="screen"
        if="$(var guidance)">
    <param name="target_latitude_deg" value="$(var target_latitude_deg)"/>
    <param name="target_longitude_deg" value="$(var target_longitude_deg)"/>
  </node>
</launch>
