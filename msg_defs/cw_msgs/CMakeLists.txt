cmake_minimum_required(VERSION 3.8)
project(cw_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/WindSample.msg"
  "msg/WindStatistics.msg"
  "msg/VehicleWarning.msg"
  "msg/WindWarning.msg"
  "msg/VehicleForecast.msg"
  "msg/WarningForecast.msg"
  "msg/SurfaceBuildProgress.msg"
  "msg/SurfaceUpdate.msg"
  "msg/SurfaceBuildPoint.msg"
  "msg/SurfaceBuildHistory.msg"
  DEPENDENCIES std_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
