"""Exception types. Every error carries a short ``reason`` code (used by the node's counters).

Every message is one line of printable text of at most :data:`MAX_MESSAGE` characters (control
characters escaped, whitespace runs folded), so it can go into a log line or a service reply as is.
A :class:`DefinitionError` never quotes the text of the file it reports on: it names the file (a
short escaped excerpt of its path), key paths (escaped, each key shortened) and line/column.
"""

MAX_MESSAGE = 500            # characters of str(error) for every PkmDynamicsError
MAX_DEFINITION_MESSAGE = 440  # leaves room for a prefix such as "pkm-dynamics: definition: "
MAX_PROBLEM = 200            # characters of one problem of a DefinitionError
MAX_SOURCE = 120             # characters of the source (file name) of a DefinitionError


def one_line(text, limit=MAX_MESSAGE):
    """``text`` as one printable line of at most ``limit`` characters (why: logs and replies)."""
    parts = []
    for ch in str(text):
        if ch.isspace():
            parts.append(" ")
        elif ch.isprintable():
            parts.append(ch)
        else:
            parts.append(ascii(ch)[1:-1])
    line = " ".join("".join(parts).split())
    return line if len(line) <= limit else line[:limit - 3] + "..."


def excerpt(text, limit=40):
    """A short escaped excerpt of ``text`` keeping its start and end (a file name, a key)."""
    text = str(text)
    text = text if len(text) <= 4 * limit else text[:2 * limit] + " " + text[-2 * limit:]
    line = one_line(text, 10 * limit)
    if len(line) <= limit:
        return line
    head = (limit - 3) // 2
    return line[:head] + "..." + line[len(line) - (limit - 3 - head):]


class PkmDynamicsError(Exception):
    """Base class of every error this package raises on purpose."""

    reason = "error"

    def __str__(self):
        return one_line(super().__str__(), MAX_MESSAGE)


class DefinitionError(PkmDynamicsError):
    """A robot definition is invalid. ``problems`` lists every finding as 'key.path: message'.

    ``str()`` is ``source: problem; problem; ... and N more problems`` in at most
    MAX_DEFINITION_MESSAGE characters; every problem is at most MAX_PROBLEM characters.
    """

    reason = "definition"

    def __init__(self, problems, source="<definition>"):
        if isinstance(problems, str):
            problems = [problems]
        self.problems = [one_line(p, MAX_PROBLEM) for p in problems]
        self.source = excerpt(source, MAX_SOURCE)
        super().__init__(_join_problems(self.source, self.problems))


def _join_problems(source, problems, limit=MAX_DEFINITION_MESSAGE):
    """'source: p1; p2; and N more problems', as many whole problems as fit in ``limit``."""
    text = f"{source}: "
    for k, p in enumerate(problems):
        rest = len(problems) - k - 1
        tail = f"; and {rest} more problem{'s' if rest > 1 else ''}" if rest else ""
        piece = ("; " if k else "") + p
        if len(text) + len(piece) + len(tail) > limit:
            more = len(problems) - k
            return (text.rstrip("; ") + ("; " if k else "") +
                    f"and {more} more problem{'s' if more > 1 else ''}")[:limit]
        text += piece
    return text


class ValuesFileError(DefinitionError):
    """A values file (artifact/values_file.py) is unreadable, malformed or made for another robot or
    structure; ``problems`` and ``str()`` as for a DefinitionError (the file named, never quoted)."""

    reason = "values_file"


class StateError(PkmDynamicsError):
    """A platform state is unusable: NaN/inf, a non-unit quaternion, a DOF violation, bad shape."""

    reason = "invalid_state"


class IKError(PkmDynamicsError):
    """The leg inverse kinematics did not converge (pose outside the workspace)."""

    reason = "ik_failure"


class OutsideLimitsError(IKError):
    """The IK solution violates a joint limit of the definition (``limits``): outside the workspace."""

    reason = "outside_limits"


class ForwardKinematicsError(PkmDynamicsError):
    """The platform pose of given actuator positions: Newton did not converge, or it converged on
    another assembly mode of the platform than the one of the definition's home."""

    reason = "fk_failure"


class SingularityError(PkmDynamicsError):
    """A leg Jacobian or the inverse Jacobian J_s^qa is too ill-conditioned to give a torque."""

    reason = "singular"


class ArtifactError(PkmDynamicsError):
    """A precompiled model is missing, stale (structure hash mismatch) or damaged."""

    reason = "artifact"
