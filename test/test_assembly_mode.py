"""No silent assembly-mode switch (issue 8 item 3).

- The delta example of the issue: home, the pose [0.346, -0.277, -0.286], home again. Home must
  give [-1.84, -1.84, -1.84] every time (it gave [4.06, -0.22, -0.22] once leg 1 had jumped), and
  the far pose is solved in the home mode (checked with the delta's own elbow/universal-joint
  angles, not with the signature code) or refused as another mode.
- The branch signature separates the branches, checked per robot without knowing the robot: every
  IK solution at home that Newton finds from random seeds and that differs from the home solution
  (mod 2π) has another signature.
- Per robot and backend: a warm start poisoned with another branch's solution gives the home
  efforts anyway and leaves the home branch in the Data. Without the check Newton converges at
  once to the poisoned branch and the efforts differ.
"""

import math
from pathlib import Path

import numpy as np
import pytest

from pkm_dynamics import ArtifactError, IKError, load_model
from pkm_dynamics.kinematics.ik import IK_TOLERANCE

ROBOTS_DIR = Path(__file__).resolve().parent.parent / "config" / "robots"
EXTRA_DIR = Path(__file__).resolve().parent / "robots"
ROBOT_FILES = sorted(ROBOTS_DIR.glob("*.yaml")) + sorted(EXTRA_DIR.glob("*.yaml"))
# robots outside config/robots: the universal joints written the other way round (another sign of
# alpha, an offset theta), so the branch signature's bits come out differently than for the originals
VARIANTS = {
    "deltaflip": ("delta", "  - {type: R, alpha: pi/2}          # q3  /", "  - {type: R, alpha: -pi/2, theta: 0.3}"),
    "UPSmirror": ("6UPS", "  - {type: R, alpha: pi/2}          # q2 /", "  - {type: R, alpha: -pi/2}"),
}
ROBOT_IDS = [p.stem for p in ROBOT_FILES] + sorted(VARIANTS)


@pytest.fixture(scope="module")
def robot_file(tmp_path_factory):
    folder = tmp_path_factory.mktemp("variants")
    paths = {p.stem: p for p in ROBOT_FILES}
    for name, (source, old, new) in VARIANTS.items():
        text = (ROBOTS_DIR / f"{source}.yaml").read_text()
        assert old in text and f"name: {source}\n" in text
        paths[name] = folder / f"{name}.yaml"
        paths[name].write_text(text.replace(old, new, 1).replace(f"name: {source}\n", f"name: {name}\n", 1))
    return paths.__getitem__
FAR = [0.346, -0.277, -0.286]
IDENTITY = [0.0, 0.0, 0.0, 1.0]


def model_for(path, backend):
    try:
        return load_model(path, backend=backend)
    except ArtifactError as exc:
        pytest.skip(f"no {backend} backend: {exc}")


def home_state(model):
    return model.home_position.tolist(), model.home_quaternion.tolist()


def delta_mode_ok(q_legs):
    """The delta's home mode in its own joint angles: elbow sin(q2) > 0, universal joint cos(q3) > 0."""
    return all(math.sin(q[1]) > 0 and math.cos(q[2]) > 0 for q in q_legs)


@pytest.mark.parametrize("backend", ["c", "python"])
def test_delta_example_of_the_issue(backend):
    model = model_for(ROBOTS_DIR / "delta.yaml", backend)
    home = home_state(model)
    first = model.inverse_dynamics(*home).actuator_efforts
    assert np.allclose(first, [-1.84, -1.84, -1.84], atol=5e-3)
    try:
        far = model.inverse_dynamics(FAR, IDENTITY)
    except IKError as exc:
        assert "another assembly mode" in str(exc)
    else:
        assert delta_mode_ok(far.leg_joint_positions), far.leg_joint_positions
    again = model.inverse_dynamics(*home)
    assert np.allclose(again.actuator_efforts, first, rtol=0, atol=1e-12), again.actuator_efforts
    assert delta_mode_ok(again.leg_joint_positions) and delta_mode_ok(model.data.q)
    # the same sequence as one batch agrees with the single states
    batch = model.inverse_dynamics([home[0], FAR, home[0]], [IDENTITY] * 3, *[np.zeros((3, 3))] * 4,
                                   data=model.create_data())
    assert np.allclose(batch.actuator_efforts[[0, 2]], [first, first], rtol=0, atol=1e-12)
    assert all(delta_mode_ok(q) for q in batch.leg_joint_positions)


def test_delta_example_same_on_both_backends():
    c, py = model_for(ROBOTS_DIR / "delta.yaml", "c"), model_for(ROBOTS_DIR / "delta.yaml", "python")
    for state in (home_state(c), (FAR, IDENTITY), home_state(c)):
        a, b = c.inverse_dynamics(*state), py.inverse_dynamics(*state)
        assert np.allclose(a.actuator_efforts, b.actuator_efforts, rtol=0, atol=1e-10)
        assert np.allclose(a.leg_joint_positions, b.leg_joint_positions, rtol=0, atol=1e-10)


def ik_solutions_at_home(model, leg, n_seeds=150, seed=3):
    """Distinct IK solutions (revolute joints mod 2π) of ``leg`` at home from random seeds."""
    solver = model._solvers[leg]
    pos, rot = model.home_position.tolist(), model.values.home_rotation.tolist()
    target = solver.target(pos, rot)
    revolute = [row["type"] == "R" for row in solver.chain]
    rng = np.random.default_rng(seed)
    found = {}
    home = np.array(solver.home)
    for _ in range(n_seeds):
        q0 = home + rng.uniform(-math.pi, math.pi, len(home)) * np.where(revolute, 1.0, 0.0) \
            + rng.uniform(-0.5, 0.5, len(home)) * np.where(revolute, 0.0, 1.0) * np.abs(home).max()
        q0 = q0 * np.where(revolute, 1.0, rng.choice([-1.0, 1.0]))
        q, res, _, b, x = solver._newton(target, q0.tolist())
        if not res < IK_TOLERANCE:
            continue
        key = tuple(np.round(np.where(revolute, (np.array(q) - home + math.pi) % (2 * math.pi) - math.pi,
                                      np.array(q) - home), 6))
        found.setdefault(key, (q, solver.signature(q, x, b)))
    return found


@pytest.mark.parametrize("robot", ROBOT_IDS)
def test_signature_separates_the_branches(robot_file, robot):
    model = model_for(robot_file(robot), "python")
    for leg in range(len(model._solvers)):
        solver = model._solvers[leg]
        found = ik_solutions_at_home(model, leg)
        home_key = tuple([0.0] * len(solver.home))
        assert home_key in found and found[home_key][1] == solver.branch
        others = {k: v for k, v in found.items() if max(abs(x) for x in k) > 1e-4}
        assert others, f"leg {leg + 1}: no other branch found (the test would be vacuous)"
        same = [v[0] for v in others.values() if v[1] == solver.branch]
        assert not same, f"leg {leg + 1}: other solutions with the home signature: {same}"


@pytest.mark.parametrize("backend", ["c", "python"])
@pytest.mark.parametrize("robot", ROBOT_IDS)
def test_poisoned_warm_start_is_not_followed(robot_file, robot, backend):
    model = model_for(robot_file(robot), backend)
    home = home_state(model)
    want = model.inverse_dynamics(*home, data=model.create_data())
    others = [v[0] for k, v in ik_solutions_at_home(model, 0).items() if max(abs(x) for x in k) > 1e-4]
    assert others
    for wrong in others:
        data = model.create_data()
        data.q = [wrong] + data.q[1:]
        got = model.inverse_dynamics(*home, data=data)
        assert np.allclose(got.actuator_efforts, want.actuator_efforts, rtol=0, atol=1e-9), (wrong, got.actuator_efforts)
        assert np.allclose(data.q[0], want.leg_joint_positions[0], rtol=0, atol=1e-9)
        batch = model.inverse_dynamics(*[np.array([v]) for v in home], *[np.zeros((1, 3))] * 4,
                                       data=_poisoned(model, wrong))
        assert np.allclose(batch.actuator_efforts[0], want.actuator_efforts, rtol=0, atol=1e-9)


def _poisoned(model, wrong):
    data = model.create_data()
    data.q = [wrong] + data.q[1:]
    return data
