# Source this file (bash or zsh) to use mmr without a ROS 2 install:
#     source scripts/env.sh
# It activates .venv (ROS 2 Jazzy from PyPI wheels), points AMENT_PREFIX_PATH/CMAKE_PREFIX_PATH at
# it, keeps DDS discovery on this host, and sources the colcon install space of ros2_ws/.
# On a full ROS 2 install use `source /opt/ros/jazzy/setup.bash && source ros2_ws/install/setup.bash`
# instead.
#
# Discovery: ROS_AUTOMATIC_DISCOVERY_RANGE defaults to LOCALHOST here (Fast DDS otherwise
# multicasts to 239.255.0.1). To spread the graph over a lab network, export
# ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET and a ROS_DOMAIN_ID shared by the machines before sourcing;
# see docs/network.md.
if [ -n "${BASH_SOURCE[0]:-}" ]; then _mmr_here="${BASH_SOURCE[0]}"; else _mmr_here="${(%):-%x}"; fi
MMR_ROOT="$(cd "$(dirname "$_mmr_here")/.." && pwd)"
export MMR_ROOT
_mmr_venv="${MMR_VENV:-$MMR_ROOT/.venv}"
if [ ! -x "$_mmr_venv/bin/python" ]; then
  echo "mmr: $_mmr_venv does not exist: run scripts/setup.sh (or make setup) first." >&2
  return 1 2>/dev/null || exit 1
fi
# shellcheck disable=SC1091
VIRTUAL_ENV_DISABLE_PROMPT=1 source "$_mmr_venv/bin/activate"
case ":${AMENT_PREFIX_PATH:-}:" in *":$_mmr_venv:"*) ;; *) export AMENT_PREFIX_PATH="$_mmr_venv${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}" ;; esac
case ":${CMAKE_PREFIX_PATH:-}:" in *":$_mmr_venv:"*) ;; *) export CMAKE_PREFIX_PATH="$_mmr_venv${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}" ;; esac
# The wheels' shared libraries: the ros_wheels_bootstrapper re-executes Python with these, but
# compiled tools (cmake-built tests, fastdds) need them too.
_mmr_py="$(ls -d "$_mmr_venv"/lib/python3.* 2>/dev/null | head -n 1)"
for _mmr_lib in "$_mmr_venv/lib" "$_mmr_py"/site-packages/ros_*.libs; do
  [ -d "$_mmr_lib" ] || continue
  case ":${LD_LIBRARY_PATH:-}:" in *":$_mmr_lib:"*) ;; *) export LD_LIBRARY_PATH="$_mmr_lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}" ;; esac
done
export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
# What a ROS 2 install's setup.bash sets; ros2 bag writes it into a bag's metadata.
export ROS_DISTRO="${ROS_DISTRO:-jazzy}"
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
if [ "${1:-}" != "--no-workspace" ]; then
  if [ -f "$MMR_ROOT/ros2_ws/install/local_setup.bash" ]; then
    if [ -n "${ZSH_VERSION:-}" ]; then
      # shellcheck disable=SC1091
      source "$MMR_ROOT/ros2_ws/install/local_setup.zsh"
    else
      # shellcheck disable=SC1091
      source "$MMR_ROOT/ros2_ws/install/local_setup.bash"
    fi
    # The `mmr` command (ros2 run mmr_bringup mmr ... on a full ROS 2 install).
    case ":$PATH:" in *":$MMR_ROOT/ros2_ws/install/mmr_bringup/lib/mmr_bringup:"*) ;; *) export PATH="$MMR_ROOT/ros2_ws/install/mmr_bringup/lib/mmr_bringup:$PATH" ;; esac
  elif [ -z "${MMR_ENV_QUIET:-}" ]; then
    echo "mmr: ros2_ws is not built yet: run scripts/setup.sh (or make setup)." >&2
  fi
fi
unset _mmr_here _mmr_venv _mmr_py _mmr_lib
