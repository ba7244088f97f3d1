cmake_minimum_required(VERSION 3.16)
project(execplain_interfaces)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/NamedValues.msg"
  "msg/Sample.msg"
  "msg/Literal.msg"
  "msg/Cause.msg"
  "msg/Violation.msg"
  "srv/SampleParameters.srv"
  "srv/Explain.srv"
  "srv/Diagnose.srv"
  "srv/RecordExperience.srv"
  "srv/Learn.srv"
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
