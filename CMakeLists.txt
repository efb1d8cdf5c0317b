# pkm_dynamics: ONE ament_cmake package = the Python library + node + the interfaces in msg_schemas/.
#
# Why one package (and not an ament_python root with a nested interface package): colcon,
# catkin_pkg, rosdep and bloom all stop at the first package.xml they meet, so a package nested
# in msg_schemas/ is invisible to a plain `colcon build` in a workspace (the node then dies with an
# ImportError), rosdep sees an unknown key and bloom cannot release it. A Python-only package
# (ament_python) cannot generate interfaces, so the root is ament_cmake: it generates the
# messages as pkm_dynamics/msg/PlatformState, pkm_dynamics/srv/EvaluateInverseDynamics and
# pkm_dynamics/srv/RegenerateModel, and installs the library next to them. `pip install .`
# (setup.py, no ROS) still installs the library alone.
#
# The Jazzy conflict (ros2/rosidl_python#141): rosidl_generator_py installs the generated Python
# package with ament_python_install_package(${PROJECT_NAME}); a second
# ament_python_install_package(pkm_dynamics) fails at configure time (duplicate targets
# ament_cmake_python_copy_pkm_dynamics / ..._build_pkm_dynamics_egg, and "has been installed
# before"). Calling ours first (the audio_common workaround) needs rosidl_python#187, never
# merged; the later fix (ament_cmake#587 DEPENDS + rosidl_python#254) is not in Jazzy. So the
# library is installed with plain install(DIRECTORY) rules declared AFTER
# rosidl_generate_interfaces: install rules run in declaration order, so our files land in the
# same site-packages/pkm_dynamics and our __init__.py replaces the empty generated one. The
# generated package's egg-info (one distribution `pkm_dynamics`) is kept.
# pkm_dynamics/__init__.py extends its __path__ (pkgutil.extend_path), so the dev venv, where the
# library is an editable install and only the interfaces are built (PKM_DYNAMICS_INTERFACES_ONLY),
# sees the generated pkm_dynamics.msg/.srv of .ros_ws as part of the same package.
cmake_minimum_required(VERSION 3.8)
project(pkm_dynamics C CXX)

option(PKM_DYNAMICS_INTERFACES_ONLY
  "build and install only the interfaces (the dev venv has the library as an editable install)"
  OFF)

find_package(ament_cmake REQUIRED)
find_package(ament_cmake_python REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(sensor_msgs REQUIRED)

# The .msg/.srv stay in msg_schemas/ (the design card's top level); absolute base path + relative
# path tuples keep the interface names pkm_dynamics/msg/... and pkm_dynamics/srv/... Every file
# there is generated (a new one needs no edit here; CONFIGURE_DEPENDS re-globs on build).
set(_schemas "${CMAKE_CURRENT_SOURCE_DIR}/msg_schemas")
file(GLOB _interface_files RELATIVE "${_schemas}" CONFIGURE_DEPENDS
  "${_schemas}/msg/*.msg" "${_schemas}/srv/*.srv" "${_schemas}/action/*.action")
list(SORT _interface_files)
set(_interface_tuples "")
foreach(_file ${_interface_files})
  list(APPEND _interface_tuples "${_schemas}:${_file}")
endforeach()
rosidl_generate_interfaces(${PROJECT_NAME}
  ${_interface_tuples}
  DEPENDENCIES std_msgs geometry_msgs sensor_msgs
)
ament_export_dependencies(rosidl_default_runtime)

# The library's own pkm_dynamics/__init__.py replaces the empty generated one (see above), also in
# the interfaces-only build: it extends __path__ so the two halves of the package meet.
_ament_cmake_python_get_python_install_dir()
install(FILES pkm_dynamics/__init__.py DESTINATION "${PYTHON_INSTALL_DIR}/${PROJECT_NAME}")

if(NOT PKM_DYNAMICS_INTERFACES_ONLY)
  install(DIRECTORY pkm_dynamics/ DESTINATION "${PYTHON_INSTALL_DIR}/${PROJECT_NAME}"
    PATTERN "__pycache__" EXCLUDE
    PATTERN "*.pyc" EXCLUDE
    PATTERN "*.so" EXCLUDE)

  # Executables where `ros2 run pkm_dynamics <exe>` looks (lib/<package>); the shebang is the
  # interpreter CMake found (the one whose site-packages PYTHON_INSTALL_DIR is), as setuptools does.
  get_executable_path(_python Python3::Interpreter CONFIGURE)
  foreach(_entry "pkm_dynamics_node:pkm_dynamics.ros.node" "pkm-dynamics:pkm_dynamics.cli.main")
    string(REPLACE ":" ";" _entry "${_entry}")
    list(GET _entry 0 PKM_EXE_NAME)
    list(GET _entry 1 PKM_EXE_MODULE)
    set(PKM_PYTHON "${_python}")
    configure_file(resource/console_script.py.in "${CMAKE_CURRENT_BINARY_DIR}/scripts/${PKM_EXE_NAME}" @ONLY)
    install(PROGRAMS "${CMAKE_CURRENT_BINARY_DIR}/scripts/${PKM_EXE_NAME}"
      DESTINATION lib/${PROJECT_NAME})
  endforeach()
  # the CLI also on PATH after sourcing the install (ament's path hook adds <prefix>/bin)
  install(PROGRAMS "${CMAKE_CURRENT_BINARY_DIR}/scripts/pkm-dynamics" DESTINATION bin)

endif()

# launch and config files also in the interfaces-only build: the ament index then names a complete
# share/pkm_dynamics (get_package_share_directory) in the dev venv too.
install(DIRECTORY launch/ DESTINATION share/${PROJECT_NAME}/launch FILES_MATCHING PATTERN "*.launch.py")
install(DIRECTORY config/ DESTINATION share/${PROJECT_NAME}/config
  FILES_MATCHING PATTERN "*.yaml" PATTERN "*.xml" PATTERN "*.urdf")
install(FILES LICENSE CHANGELOG.rst DESTINATION share/${PROJECT_NAME})

ament_package()
