"""The logs in ``bags/``: ``pkm_dynamics.bags.make.make_bag`` with the Pinocchio reference as the
effort provider, so a replay compares the generated model with an independent algorithm.

    python test/pkm_reference/bags.py 3RRR --out bags/3RRR.mcap     # as the committed logs were made
"""

import argparse
import sys
from pathlib import Path

import numpy as np

if __package__ in (None, ""):           # run as a script: the test folder on sys.path
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from pkm_dynamics.bags.errors import BagError  # noqa: E402
from pkm_dynamics.bags.make import MOTIONS, command_line, make_bag  # noqa: E402
from pkm_reference.pinocchio_reference import ReferenceError_, ReferenceModel  # noqa: E402
from pkm_reference.states import Trajectory  # noqa: E402


class ReferenceEfforts:
    """Effort provider (see :class:`pkm_dynamics.bags.make.ModelEfforts`): the Pinocchio reference."""

    kind = "reference"

    def __init__(self):
        import pinocchio

        self.description = f"Pinocchio {pinocchio.__version__} reference (test/pkm_reference)"

    def __call__(self, definition, values, states):
        ref = ReferenceModel(definition, values)
        out = {"actuator_efforts": [], "actuator_positions": [], "actuator_velocities": []}
        for k in range(len(states[0])):
            try:
                r = ref.inverse_dynamics(*(s[k] for s in states))
            except ReferenceError_ as exc:
                raise BagError(f"sample {k}: the Pinocchio reference cannot evaluate it ({exc})") from None
            for key in out:
                out[key].append(np.asarray(r[key], dtype=float))
        return {k: np.array(v) for k, v in out.items()}


def sines_motion(definition, values, duration, rate):
    """The reference's own analytic motion (seed 0; moving from the first sample)."""
    f = Trajectory(values, definition.platform_dof)
    t = np.arange(int(np.floor(duration * rate + 1e-9)) + 1) / rate
    rows = [f(x) for x in t]
    return (t,) + tuple(np.array([r[k] for r in rows], dtype=float)
                        for k in ("position", "quaternion", "v", "w", "a", "dw"))


REFERENCE_MOTIONS = {**MOTIONS, "sines": sines_motion}


def make_reference_bag(robot, out, duration=2.0, rate=500.0, trajectory_name="smooth", compression="zstd"):
    """A log whose expected efforts come from the Pinocchio reference."""
    return make_bag(robot, out, duration=duration, rate=rate, trajectory_name=trajectory_name,
                    compression=compression, expected=ReferenceEfforts(), motions=REFERENCE_MOTIONS,
                    command=command_line(robot, out, duration, rate, trajectory_name))


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("robot")
    p.add_argument("--out", required=True)
    p.add_argument("--duration", type=float, default=2.0)
    p.add_argument("--rate", type=float, default=500.0)
    p.add_argument("--trajectory", default="smooth", choices=sorted(REFERENCE_MOTIONS))
    a = p.parse_args(argv)
    print(make_reference_bag(a.robot, a.out, a.duration, a.rate, a.trajectory))
    return 0


if __name__ == "__main__":
    sys.exit(main())
