"""The one place that names this project's ROS interface package.

Every node, tool and test imports the generated message and service types from here, so the
package that carries them is named once (see msg_schemas/).
"""

from pkm_dynamics_interfaces.msg import PlatformState  # noqa: F401
from pkm_dynamics_interfaces.srv import EvaluateInverseDynamics, RegenerateModel  # noqa: F401

INTERFACE_PACKAGE = "pkm_dynamics_interfaces"
