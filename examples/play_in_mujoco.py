"""Play an excitation bag (``pkm-dynamics excite``) on a simulated machine and log it like one.

The machine: the robot's MJCF export in MuJoCo with "true" values that differ from the
definition's (every body's mass ×0.8 or ×1.2, CoMs moved by up to 1 cm, inertias ×0.8–1.2) and
actuator friction (Coulomb and viscous, 15 % of each actuator's RMS effort). Feedforward (the
definition's values) + PD track the bag's platform states; the log holds the encoder positions
and the commanded efforts with noise (1e-6 m or rad, 1 % of the RMS effort), as
sensor_msgs/JointState on /joint_states at the bag's rate, for ``pkm-dynamics identify``.

    python examples/play_in_mujoco.py 6UPS excite.mcap --periods 2 --out run1.mcap
"""

import argparse
from dataclasses import replace

import numpy as np

from pkm_dynamics import load_model
from pkm_dynamics.bags.reader import input_states, read_bag
from pkm_dynamics.identification.logs import write_actuator_log
from pkm_dynamics.identification.plant import MujocoPlant

FRICTION_SHARE = 0.15


def true_machine(model, seed):
    rng = np.random.default_rng(seed)

    def body(b):
        return replace(b, mass=b.mass * rng.choice([0.8, 1.2]), com=np.asarray(b.com) + rng.uniform(-0.01, 0.01, 3),
                       inertia=np.asarray(b.inertia) * rng.uniform(0.8, 1.2))
    return model.with_values(platform=body(model.values.platform), links=[body(b) for b in model.values.links])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("robot")
    ap.add_argument("excitation", help="a bag of pkm-dynamics excite")
    ap.add_argument("--periods", type=int, default=1)
    ap.add_argument("--seed", type=int, default=0, help="noise seed (the machine itself is always seed 3)")
    ap.add_argument("--out", required=True)
    args = ap.parse_args()
    model = load_model(args.robot, parameters=3)
    states = input_states(read_bag(args.excitation))
    one = [np.asarray(a) for a in states.arrays()]
    ref = [np.concatenate([a[:-1]] * args.periods + [a[-1:]]) for a in one]     # periodic: back to back
    cad = model.inverse_dynamics(*ref)
    rms_tau = np.sqrt(np.mean(np.asarray(cad.actuator_efforts) ** 2, axis=0))
    rms_qd = np.sqrt(np.mean(np.asarray(cad.actuator_velocities) ** 2, axis=0))
    friction = {a: {"coulomb": FRICTION_SHARE * f, "viscous": FRICTION_SHARE * f / v}
                for a, f, v in zip(model.actuator_names, rms_tau, rms_qd)}
    plant = MujocoPlant(true_machine(model, 3), friction)
    ff = np.asarray(cad.actuator_efforts)
    clean = plant.run(ref, ff, control_model=model)
    noise = 0.01 * np.sqrt(np.mean(clean.efforts ** 2, axis=0))
    run = plant.run(ref, ff, control_model=model, position_noise=1e-6, effort_noise=noise, rng=args.seed)
    stamps = states.stamp_ns[0] + np.round(np.arange(len(ref[0])) * np.median(np.diff(states.stamp_ns))).astype(np.int64)
    write_actuator_log(args.out, model, stamps, run.actuator_positions, run.efforts,
                       info={"kind": "mujoco_machine", "periods": str(args.periods)})
    print(f"{model.name}: {len(stamps)} samples, tracking error max {run.position_error:.3g} m -> {args.out}")


if __name__ == "__main__":
    main()
