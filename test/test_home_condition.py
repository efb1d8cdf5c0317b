"""The README's table of κ₁(J_s^qa) at the home poses, recomputed without the model's own Jacobian.

J_s^qa maps the free rows of the platform twist to the actuator velocities (q̇_a = J ṡ). Here it
is formed column by column from central differences of the actuator positions the IK returns at
poses displaced along each free axis (a translation, or a small rotation about a frame-0 axis,
which is what the angular velocity ω is), and κ₁ = ‖J‖₁‖J⁻¹‖₁ is numpy.linalg.cond(J, 1). The
model's reported J_s^qa must agree with the finite differences, and κ₁ with the README.
"""

import re
from pathlib import Path

import numpy as np
import pytest

from pkm_dynamics.core.rotations import axis_rotation, matrix_to_quaternion

README = Path(__file__).resolve().parent.parent / "README.md"
STEP = 1e-6


def readme_home_conditions():
    """{robot: κ₁} from the table between the home-condition markers of the README."""
    text = README.read_text()
    block = re.search(r"<!-- home-condition:begin -->(.*?)<!-- home-condition:end -->", text, re.S)
    assert block, "README.md has no home-condition table"
    rows = re.findall(r"^\|\s*([\w-]+)\s*\|\s*([0-9.]+)\s*\|\s*$", block.group(1), re.M)
    return {name: float(value) for name, value in rows}


def actuator_positions(model, data, position, rotation):
    zero = [0.0, 0.0, 0.0]
    r = model.inverse_dynamics(position, matrix_to_quaternion(rotation), zero, zero, zero, zero, data=data)
    return np.asarray(r.actuator_positions, dtype=float)


def finite_difference_jacobian(model):
    """J_s^qa at home by central differences of the IK's actuator positions."""
    v = model.values
    p0, r0 = np.asarray(v.home_position, dtype=float), np.asarray(v.home_rotation, dtype=float)
    data = model.create_data()
    columns = []
    for axis in model.definition.platform_dof:
        shifted = []
        for h in (STEP, -STEP):
            if axis in ("x", "y", "z"):
                p = p0.copy()
                p["xyz".index(axis)] += h
                shifted.append(actuator_positions(model, data, p, r0))
            else:
                shifted.append(actuator_positions(model, data, p0, axis_rotation(axis[1], h) @ r0))
        columns.append((shifted[0] - shifted[1]) / (2 * STEP))
    return np.column_stack(columns)


def test_readme_lists_every_robot(models):
    assert sorted(readme_home_conditions()) == sorted(models)


@pytest.mark.parametrize("name", sorted(readme_home_conditions()))
def test_home_condition_matches_readme(models, name):
    model = models[name]
    j_fd = finite_difference_jacobian(model)
    v = model.values
    zero = [0.0, 0.0, 0.0]
    reported = model.inverse_dynamics(v.home_position, matrix_to_quaternion(v.home_rotation), zero, zero, zero,
                                      zero, data=model.create_data()).inverse_jacobian
    np.testing.assert_allclose(reported, j_fd, rtol=1e-6, atol=1e-6 * np.max(np.abs(j_fd)))
    kappa = np.linalg.cond(j_fd, 1)
    stated = readme_home_conditions()[name]
    assert abs(kappa - stated) <= 0.05 + 1e-9, f"{name}: κ₁ at home is {kappa:.3f}, README says {stated}"
    assert kappa < model.max_condition


@pytest.mark.parametrize("path", sorted((Path(__file__).resolve().parent / "robots").glob("*.yaml")),
                         ids=lambda p: p.stem)
def test_reported_jacobian_is_the_ik_derivative_outside_config(path):
    """The same finite-difference J_s^qa on robots outside config/robots."""
    from pkm_dynamics import load_model

    model = load_model(path)
    j_fd = finite_difference_jacobian(model)
    v = model.values
    zero = [0.0, 0.0, 0.0]
    reported = model.inverse_dynamics(v.home_position, matrix_to_quaternion(v.home_rotation), zero, zero, zero,
                                      zero, data=model.create_data()).inverse_jacobian
    np.testing.assert_allclose(reported, j_fd, rtol=1e-6, atol=1e-6 * np.max(np.abs(j_fd)))
    assert np.isfinite(np.linalg.cond(j_fd, 1))
