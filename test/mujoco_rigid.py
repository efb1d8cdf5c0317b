"""MuJoCo's soft equality constraints extrapolated to rigid ones (shared by the MuJoCo checks).

MuJoCo's constraints are soft: at impedance d the acceleration error is, to first order, linear in
the softness ε = (1 − d)/d. Two runs, at the export's stiff impedance and at one ten times softer,
give the rigid limit (ε = 0) by linear extrapolation."""


def soft_impedances(solver):
    """(d_stiff, d_soft): the MJCF solver's impedance and one with ten times its 1 − d."""
    d_stiff = solver["solimp"][0]
    return d_stiff, 1 - 10 * (1 - d_stiff)


def rigid_limit(a_stiff, a_soft, d_stiff, d_soft):
    """The acceleration at ε = 0 from those at impedances ``d_stiff`` and ``d_soft``."""
    e_stiff, e_soft = (1 - d_stiff) / d_stiff, (1 - d_soft) / d_soft
    return a_stiff - e_stiff * (a_soft - a_stiff) / (e_soft - e_stiff)
