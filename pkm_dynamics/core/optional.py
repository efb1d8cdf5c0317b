"""Optional dependencies: the features that need a Python package rosdep cannot install.

package.xml declares only rosdep keys that install system packages (bloom refuses pip keys), so
these packages are not dependencies of the ROS package; the dev venv and `pip install` get them
from requirements.txt. A feature whose package is missing fails with one line that names the
feature and the pip requirement (README "Optional features"), never with an ImportError traceback.
"""

import importlib

from pkm_dynamics.core.errors import PkmDynamicsError

_BAGS = "MCAP bags (make-bag, replay, plot, sim-plot, the node's recorder)"
# top-level module: (the feature that needs it, the pip requirement that installs it)
OPTIONAL = {
    "mcap": (_BAGS, "mcap-ros2-support"),
    "mcap_ros2": (_BAGS, "mcap-ros2-support"),
    "mujoco": ("the MuJoCo state mapping of pkm_dynamics.export.mjcf (qpos_qvel, platform_pose, ...)", "mujoco"),
    "dask": ("`sweep --workers N` / `--scheduler` (Dask)", "dask[distributed]"),
    "distributed": ("`sweep --workers N` / `--scheduler` (Dask)", "dask[distributed]"),
    "cvxpy": ("`identify --consistent` (the physically consistent solution, a semidefinite program)",
              "cvxpy"),
}


class MissingDependencyError(PkmDynamicsError):
    """An optional feature's package is not installed."""

    reason = "missing_dependency"


def require(module):
    """The imported ``module`` (a dotted name whose top level is a key of OPTIONAL), or a
    MissingDependencyError naming the feature and its pip requirement."""
    top = module.split(".")[0]
    feature, requirement = OPTIONAL[top]
    try:
        return importlib.import_module(module)
    except ImportError:
        raise MissingDependencyError(f"{feature} needs the Python package '{top}', which is not installed "
                                     f"(pip install '{requirement}')") from None
