"""Exception types. Every error carries a short ``reason`` code (used by the node's counters)."""


class PkmDynamicsError(Exception):
    """Base class of every error this package raises on purpose."""

    reason = "error"


class DefinitionError(PkmDynamicsError):
    """A robot definition is invalid. ``problems`` lists every finding as 'key.path: message'."""

    reason = "definition"

    def __init__(self, problems, source="<definition>"):
        if isinstance(problems, str):
            problems = [problems]
        self.problems = list(problems)
        self.source = source
        super().__init__(f"{source}: " + "; ".join(self.problems))


class StateError(PkmDynamicsError):
    """A platform state is unusable: NaN/inf, a non-unit quaternion, a DOF violation, bad shape."""

    reason = "invalid_state"


class IKError(PkmDynamicsError):
    """The leg inverse kinematics did not converge (pose outside the workspace)."""

    reason = "ik_failure"


class SingularityError(PkmDynamicsError):
    """A leg Jacobian or the inverse Jacobian J_s^qa is too ill-conditioned to give a torque."""

    reason = "singular"


class ArtifactError(PkmDynamicsError):
    """A precompiled model is missing, stale (structure hash mismatch) or damaged."""

    reason = "artifact"
