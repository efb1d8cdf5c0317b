"""The coupling-row angles for RViz on ``~/leg_joint_states``: the angles that close every leg
chain on the platform (URDF joint names of ``pkm-dynamics urdf``), positions only, at most every
``PERIOD`` s, so that robot_state_publisher, merging them with the leg joints the node publishes
for every sample, draws the closed chains. Built only for a listener; a pose whose chains do not
close is counted (``coupling_angle_failures``), never fatal."""
import time

import numpy as np
from sensor_msgs.msg import JointState

from pkm_dynamics.core.errors import PkmDynamicsError
from pkm_dynamics.core.rotations import quaternion_to_matrix
from pkm_dynamics.export.urdf import joint_names
from pkm_dynamics.kinematics.leg_frames import LegChains
from pkm_dynamics.ros.convert import f64


class CouplingAnglePublisher:
    """Publishes the coupling-row angles of the stream's samples on ``publisher``."""

    PERIOD = 0.02    # s: at most 50 Hz (a viewer's rate; the solve costs milliseconds)

    def __init__(self, publisher, stats):
        self._pub = publisher
        self._stats = stats
        self._last = -1.0
        self._cache = None          # (definition, values, LegChains, names), warm start

    def maybe_publish(self, model, header, values, legs_q, leg_shape):
        """Publish for this sample if someone listens and PERIOD has passed since the last."""
        now = time.monotonic()
        if not self._pub.get_subscription_count() or now - self._last < self.PERIOD:
            return
        self._last = now
        cache = self._cache
        if cache is None or cache[0] is not model.definition or cache[1] is not model.values:
            names = [n for leg in joint_names(model.definition) for n in leg[leg_shape[1]:]]
            cache = self._cache = [model.definition, model.values,
                                   LegChains(model.definition, model.values), names, None]
        try:
            qc = cache[2].coupling_positions(np.reshape(legs_q, leg_shape), list(values[0:3]),
                                             quaternion_to_matrix(list(values[3:7])),
                                             start=cache[4])
        except PkmDynamicsError:
            cache[4] = None
            self._stats.inc('coupling_angle_failures')
            return
        cache[4] = qc
        self._pub.publish(JointState(header=header, name=cache[3],
                                     position=f64(qc.ravel().tolist())))
