"""`pkm-dynamics export --lang c` and `--lang matlab` of actuation redundancy together with full-frame
legs (test/robots/redundant/5RUU.yaml) and with asymmetric legs (4RRR_PRR_RPR_PRR.yaml).

The checks are those of the plain redundant robots (test_export_c_redundant.py,
test_export_matlab.py): the exported library along a stream with weights and a null-space preload
per state against the NumPy evaluator (1e-12; every actuator's effort, position, velocity,
acceleration, J_s^qa, forward dynamics under the efforts), and against the Pinocchio reference
(J_s^qaᵀ τ_a = τ_s from RNEA on the legs, J_s^qa against finite differences of the reference's leg
IK, W (τ_a − p) in the range of J_s^qa). The C project of the 5-RUU is slow, the rest fast.
"""

import shutil

import pytest

from test_export_c_redundant import Built, check_reference, check_stream, ROBOTS
from test_export_matlab import check_redundant, octave  # noqa: F401 (octave: the fixture)

# J_s^qaᵀ τ_a with the finite-difference J_s^qa of the reference: what Richardson-extrapolated central
# differences of the PRR/RUU legs' IK resolve (test_redundant_legs.py FD)
FD = 1e-7

needs_gcc = pytest.mark.skipif(not shutil.which("gcc"), reason="no C compiler (gcc) on PATH")


@needs_gcc
def test_c_export_asymmetric_against_numpy_and_reference(tmp_path):
    b = Built(ROBOTS / "4RRR_PRR_RPR_PRR.yaml", tmp_path)
    assert b.model.n_actuators == 4 and b.model.definition.asymmetric
    states, loads, lines = check_stream(b, n_traj=6, n_random=3)
    check_reference(b, states, loads, lines, fd=FD)


@needs_gcc
@pytest.mark.slow
def test_c_export_full_frame_against_numpy_and_reference(tmp_path):
    b = Built(ROBOTS / "5RUU.yaml", tmp_path)
    assert b.model.n_actuators == 5 and b.model.definition.full_frame
    states, loads, lines = check_stream(b, n_traj=6, n_random=3)
    check_reference(b, states, loads, lines, fd=FD)


def test_matlab_export_asymmetric_matches_numpy(octave, tmp_path):  # noqa: F811
    check_redundant("4RRR_PRR_RPR_PRR", tmp_path, 4)


def test_matlab_export_full_frame_matches_numpy(octave, tmp_path):  # noqa: F811
    check_redundant("5RUU", tmp_path, 4)
