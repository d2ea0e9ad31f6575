# SPDX-License-Identifier: Apache-2.0
# ROS 2 interface package for the HEHPA-HIL topics (not part of the emulator's build; see package.xml).
cmake_minimum_required(VERSION 3.8)
project(hehpa)
find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
rosidl_generate_interfaces(${PROJECT_NAME}
  msg/Control.msg msg/FaultCommand.msg msg/ValveCommand.msg msg/ValveSetpoint.msg msg/Tick.msg msg/Reference.msg msg/Sensors.msg msg/Status.msg msg/Diagnostics.msg)
ament_package()
