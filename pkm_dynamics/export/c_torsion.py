"""The pieces of the exported C project that differ for a 3T2R platform (robot-definition.md,
"3T2R platforms"; the evaluator: artifact/c/pkm_torsion.c, after pkm_frame.c).

The exported API then works on the legs' loop closure: the home closes it from the seeds at the
home tool axis (values.closed_home_rotation), the warm start holds the last closed orientation
after the legs' joints, the result carries the dependent rotation (psi, the orientation, w and dw
with their dependent parts, tau_s6), the input rule is the tool axis' (w and dw without a component
along z = R e_z), and the leg / J_s^qa / terms / regressor steps are those of export/c/pkm_X_torsion.c.
For any other robot every piece is the template's own text (:func:`source_pieces`), so their
projects do not change.
"""

from pkm_dynamics.core.checks import dependent_torsion
from pkm_dynamics.export import c_legs
from pkm_dynamics.export.c_text import substitute, template

_RESULT = """
    /* 3T2R: the dependent rotation about the tool axis z = R_in e_z of the state's orientation R_in */
    double torsion;                                /* psi in R = R_in Rz(psi), rad (remainder to 2 pi) */
    double orientation[4];                         /* the platform's orientation R (x, y, z, w), w >= 0 */
    double angular_velocity[3];                    /* w with the dependent rate along z, frame 0 */
    double angular_acceleration[3];                /* dw/dt with the dependent part, frame 0 */
    double full_wrench[6];                         /* tau_s6 = [F; M about P], frame 0 (tau_s = T^T tau_s6) */"""
_VALUES = """
    double closed_home_rotation[9];                /* 3T2R: home_rotation with the dependent rotation about
                                                      its tool axis (the legs' loop closure), row-major */"""
_TOOL_AXIS = """    for (k = 1; k < 4; k += 2)          /* 3T2R: w and dw have no component along the tool axis R e_z */
        if (!(fabs(X[9 + 3 * k] * X[2] + X[10 + 3 * k] * X[5] + X[11 + 3 * k] * X[8]) <= o->dof_tolerance))
            return PKM_X_DOF_VIOLATION;
"""
_RESULT_EXTRA = """    {   /* 3T2R: psi, R, w, dw, tau_s6 after the kernel's outputs (artifact/c/pkm_torsion.c) */
        const double *extra = q + NLEGS * NT;
        r->torsion = extra[0];
        memcpy(r->orientation, extra + 1, sizeof r->orientation);
        memcpy(r->angular_velocity, extra + 5, sizeof r->angular_velocity);
        memcpy(r->angular_acceleration, extra + 8, sizeof r->angular_acceleration);
        memcpy(r->full_wrench, extra + 11, sizeof r->full_wrench);
    }
"""


_FK_TILT_AXES = """    {   /* 3T2R: J_s^qa's angular columns are the tilts about the closed orientation's x and y axes
           (row-major after the legs' joints in the warm start); the rotation about z is the legs' */
        const double tx = ang[0], ty = ang[1];
        for (i = 0; i < 3; i++) ang[i] = closed[3 * i] * tx + closed[3 * i + 1] * ty;
    }
"""


def header_pieces(definition):
    """The header's pieces: the result's and the values' extra fields, the warm start's size."""
    on = dependent_torsion(definition.platform_dof)
    return {"RESULT_TORSION": _RESULT if on else "", "VALUES_TORSION": _VALUES if on else "",
            "WARM_ROTATION": " + 9" if on else "", "WARM_DOC": "; then the closed orientation (3T2R)" if on else ""}


def source_pieces(definition):
    """The source's pieces (``TERMS_B``: the generated functions' B argument of the other robots)."""
    terms_b = "bi, " if definition.full_frame else ""
    nq = "NQ" if definition.full_frame else "NT"
    plain = {
        "TORSION_API": "", "NWARM": f"NLEGS * {nq}", "HOME_CLOSURE": "", "TOOL_AXIS_CHECK": "", "RESULT_EXTRA": "",
        "WORKSPACE_HOME": c_legs.home_solution(definition),
        "TERMS_CALL": f"    dynamics_terms(X, qq, {terms_b}v->packed_parameters, out);",
        "FK_STEP_ARG": "", "FK_STEP_CALL": "", "FK_TILT_AXES": "",
        "REGRESSOR_CALL": f"    regressor(X, qq, {terms_b}v->packed_parameters, y);"}
    if not dependent_torsion(definition.platform_dof):
        return plain
    return plain | {
        "TORSION_API": substitute(template("pkm_X_torsion.c"), definition), "NWARM": "NLEGS * NQ + 9",
        "HOME_CLOSURE": "    st = pkm_X_torsion_home(v, X, qq, G, v->packed_options, info);\n"
                        "    if (st) return (pkm_X_status)st;\n",
        "TOOL_AXIS_CHECK": _TOOL_AXIS, "RESULT_EXTRA": _RESULT_EXTRA,
        "FK_STEP_ARG": ", const double *closed", "FK_STEP_CALL": ", qq + NLEGS * NQ", "FK_TILT_AXES": _FK_TILT_AXES,
        "WORKSPACE_HOME": "    memcpy(ws->q_home, v->packed_geometry + G_HOME, sizeof(double) * NLEGS * NQ);\n"
                          "    memcpy(ws->q_home + NLEGS * NQ, v->closed_home_rotation, sizeof(double) * 9);",
        "TERMS_CALL": "    st = pkm_X_torsion_terms(X, qq, bi, v->packed_parameters, v->packed_geometry, out);\n"
                      "    if (st) return (pkm_X_status)st;",
        "REGRESSOR_CALL": "    pkm_X_torsion_regressor(qq, bi, v->packed_parameters, y);",
        "ANG_FREE": "1, 1, 1"}          # the tool axis' rule instead of the frame-0 axes' (TOOL_AXIS_CHECK)


def bi_size(definition):
    """The B buffer of the API's leg steps: the legs' J_B^+, and for 3T2R the closed state and T."""
    if dependent_torsion(definition.platform_dof):
        return "NLEGS * 6 * NQ + 21 + 6 * DOF"
    return "NLEGS * 6 * NQ" if definition.full_frame else "NLEGS * NT * NT"


def default_fields(src, arr):
    """The default values' extra initializers: a 3T2R platform's closed home orientation (the model's)."""
    if not dependent_torsion(src.definition.platform_dof):
        return []
    return [arr(src.model.closed_home_rotation.ravel())]
