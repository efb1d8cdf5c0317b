"""Library demo: ``python -m pkm_dynamics.cli.demo [ROBOT]`` (default 3RRR).

Loads (or, the first time, generates) the precompiled model, evaluates the built-in smooth
trajectory around home and prints a short table of actuator efforts.
"""

import sys
import time

from pkm_dynamics import load_model
from pkm_dynamics.cli.main import print_effort_table
from pkm_dynamics.core.errors import PkmDynamicsError
from pkm_dynamics.kinematics.trajectory import smooth_trajectory


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    robot = argv[0] if argv else "3RRR"
    try:
        t0 = time.perf_counter()
        model = load_model(robot)
        print(f"model {model.name} ({model.dof} DOF {list(model.platform_dof)}, backend {model.backend}) "
              f"ready in {time.perf_counter() - t0:.2f} s: {model.model_path}")
        tr = smooth_trajectory(model.definition, model.values, duration=2.0, rate=500.0)
        t0 = time.perf_counter()
        r = model.inverse_dynamics(tr.position, tr.quaternion, tr.linear_velocity, tr.angular_velocity,
                                   tr.linear_acceleration, tr.angular_acceleration)
        dt = time.perf_counter() - t0
    except PkmDynamicsError as exc:
        sys.stderr.write(f"demo: {exc}\n")
        return 2
    print(f"built-in trajectory: {len(tr.t)} states at 500 Hz around home, every free DOF moving\n")
    print_effort_table(model, tr.t, r.actuator_efforts)
    print(f"\n{len(tr.t)} states in {dt * 1e3:.1f} ms ({len(tr.t) / dt:,.0f} states/s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
