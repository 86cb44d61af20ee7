cmake_minimum_required(VERSION 3.16)
project(cable_transport_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(builtin_interfaces REQUIRED)

set(msg_files
  "msg/BodyState.msg"
  "msg/SystemState.msg"
  "msg/PayloadReference.msg"
  "msg/InternalMotion.msg"
  "msg/TaskSpaceCommand.msg"
  "msg/TensionVector.msg"
  "msg/AnchorReference.msg"
  "msg/AnchorReferenceArray.msg"
  "msg/UavCommand.msg"
  "msg/UavCommandArray.msg"
  "msg/GroundCommand.msg"
  "msg/PlannedFormation.msg"
)

rosidl_generate_interfaces(${PROJECT_NAME}
  ${msg_files}
  DEPENDENCIES builtin_interfaces std_msgs geometry_msgs
)

ament_export_dependencies(rosidl_default_runtime)

# The ros-jazzy-* wheels from PyPI export <pkg>::<pkg>__rosidl_generator_py targets
# whose INTERFACE_INCLUDE_DIRECTORIES name the wheel build host's Python and numpy
# include dirs (/opt/python/cp311-cp311/...), which do not exist here; CMake then stops
# at generate time with "Imported target ... includes non-existent path". Point every
# such imported target at this machine's Python and numpy (done last, so the targets
# imported by rosidl_generate_interfaces are covered too). On a real ROS install the
# directories are the same ones, so this is a no-op there.
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module NumPy)
get_directory_property(_imported_targets IMPORTED_TARGETS)
foreach(_tgt IN LISTS _imported_targets)
  if(_tgt MATCHES "__rosidl_generator_py$")
    set_target_properties(${_tgt} PROPERTIES
      INTERFACE_INCLUDE_DIRECTORIES "${Python3_INCLUDE_DIRS};${Python3_NumPy_INCLUDE_DIRS}")
  endif()
endforeach()

ament_package()
