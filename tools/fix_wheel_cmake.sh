#!/usr/bin/env bash
# Rewrite the wheel builder's Python paths in the CMake files shipped by the ros-jazzy-* wheels
# (docs/ros2-wheels.md, "What the wheels get wrong", 2). Idempotent.
set -euo pipefail
VENV=${1:?usage: fix_wheel_cmake.sh VENV}
PY="$VENV/bin/python"
SP=$("$PY" -c "import site;print(site.getsitepackages()[0])")
INC=$("$PY" -c "import sysconfig;print(sysconfig.get_paths()['include'])")
files=$(grep -rl /opt/python/cp311-cp311 "$VENV/share" --include='*.cmake' 2>/dev/null || true)
if [ -n "$files" ]; then
  echo "$files" | xargs sed -i \
    "s#/opt/python/cp311-cp311/include/python3.11#$INC#g; s#/opt/python/cp311-cp311/lib/python3.11/site-packages#$SP#g"
fi
touch "$VENV/COLCON_IGNORE"
