# Source this file (POSIX sh) to get the ROS 2 environment of this repository:
#   . tools/ros_env.sh
# It uses the venv in $PKM_VENV (default: <repo>/.venv) and the interface build in
# $PKM_ROS_WS (default: <repo>/.ros_ws). Safe to source more than once.
if [ -n "${BASH_SOURCE:-}" ]; then
  _pkm_here=$(cd "$(dirname "${BASH_SOURCE}")" && pwd)
else
  _pkm_here=$(cd "$(dirname "$0")" && pwd)
fi
PKM_ROOT=${PKM_ROOT:-$(cd "$_pkm_here/.." && pwd)}
PKM_VENV=${PKM_VENV:-$PKM_ROOT/.venv}
PKM_ROS_WS=${PKM_ROS_WS:-$PKM_ROOT/.ros_ws}
export PKM_ROOT PKM_VENV PKM_ROS_WS
export VIRTUAL_ENV="$PKM_VENV"
case ":$PATH:" in *":$PKM_VENV/bin:"*) ;; *) PATH="$PKM_VENV/bin:$PATH" ;; esac
export PATH
# The wheels install the ament index into the venv prefix; CMake and rclpy find it only through these.
case ":${AMENT_PREFIX_PATH:-}:" in *":$PKM_VENV:"*) ;; *) AMENT_PREFIX_PATH="$PKM_VENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}" ;; esac
case ":${CMAKE_PREFIX_PATH:-}:" in *":$PKM_VENV:"*) ;; *) CMAKE_PREFIX_PATH="$PKM_VENV${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}" ;; esac
export AMENT_PREFIX_PATH CMAKE_PREFIX_PATH
export ROS_AUTOMATIC_DISCOVERY_RANGE=${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}
export RMW_IMPLEMENTATION=${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}
if [ -f "$PKM_ROS_WS/install/local_setup.sh" ]; then
  # colcon's local_setup.sh needs COLCON_CURRENT_PREFIX when sourced from another directory
  COLCON_CURRENT_PREFIX="$PKM_ROS_WS/install"
  export COLCON_CURRENT_PREFIX
  . "$PKM_ROS_WS/install/local_setup.sh"
  unset COLCON_CURRENT_PREFIX
fi
unset _pkm_here
