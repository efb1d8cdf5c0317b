#!/usr/bin/env bash
# Build the Pinocchio peer (bench/bench_c.py calls this). Pinocchio's headers and libraries come
# from the `pin` wheel (cmeel.prefix), Eigen from cmeel-eigen; both in the project's venv.
#   bench/pinocchio_peer/build.sh OUT_EXE [PYTHON]
set -euo pipefail
OUT=$1
PY=${2:-python3}
PREFIX=$("$PY" -c 'import cmeel, os; print(os.path.join(os.path.dirname(cmeel.__file__), "..", "cmeel.prefix"))' 2>/dev/null \
         || "$PY" -c 'import pinocchio, os; print(os.path.join(os.path.dirname(pinocchio.__file__), "..", "..", "..", "..", "..", "cmeel.prefix"))')
PREFIX=$(cd "$PREFIX" && pwd)
HERE=$(cd "$(dirname "$0")" && pwd)
exec "${CXX:-g++}" -std=c++17 -O3 -DNDEBUG -I"$PREFIX/include" -I"$PREFIX/include/eigen3" \
  -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS \
  -DBOOST_FUSION_INVOKE_MAX_ARITY=12 -DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION "$HERE/peer.cpp" -o "$OUT" \
  -L"$PREFIX/lib" -Wl,-rpath,"$PREFIX/lib" -lpinocchio_default
