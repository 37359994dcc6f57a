<?xml version="1.0"?>
<!--
  opening_node and, unless record:=false, the recorder, in one namespace; with live:=true also
  live_view (the topics live on Foxglove's WebSocket protocol at ws://127.0.0.1:8765):
    ros2 launch parafoil_sim parafoil.launch.xml
    ros2 launch parafoil_sim parafoil.launch.xml namespace:=/drop2 record:=false
    ros2 launch parafoil_sim parafoil.launch.xml live:=true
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

  <node pkg="parafoil_sim" exec="opening_node" namespace="$(var namespace)" output="screen">
    <param from="$(var params_file)"/>
  </node>
  <node pkg="parafoil_sim" exec="recorder" namespace="$(var namespace)" output="screen"
        if="$(var record)">
    <param from="$(find-pkg-share parafoil_sim)/config/recorder.yaml"/>
  </node>
  <node pkg="parafoil_sim" exec="live_view" namespace="$(var namespace)" output="screen"
        if="$(var live)"/>
</launch>
