"""The MATLAB/Octave functions of an asymmetric PKM (a leg's own chain, coupling_joint or links).

matlab.py's functions with one change: the leg IK calls the generated ``leg_ik`` of each leg's
structure (``pkm_<name>_gen_leg_ik``, ``..._gen_leg_ik_s<k>``, with the leg's parameter offset where
its own chain has values) through ``pkm_<name>_leg_ik(v, i, q)``, written here from the definition
(kinematics/ik.py ``leg_ik_binding``: the same binding as the NumPy evaluator's). The straight-line
platform functions already call each leg's own helpers (matlab_code.py translates the calls).
Every leg has the same number of leg joints (the method restriction), so q stays n_legs x
n_leg_joints.
"""

from pkm_dynamics.export.matlab_code import function_name
from pkm_dynamics.kinematics.ik import leg_ik_binding

_SQUARE_CALL = "fk = pkm_X_gen_leg_ik(qi, v.parameters);"
_LEG_CALL = "fk = pkm_X_leg_ik(v, i, qi);"


def leg_ik(definition, prefix):
    """The text of ``<prefix>_leg_ik.m``: leg i's generated leg_ik at q (its coupling point and
    Jacobian in frame A_i, as pkm_X_gen_leg_ik returns them)."""
    lines = [f"function fk = {prefix}_leg_ik(v, i, q)",
             "% The generated leg_ik of leg i's structure (legs of one structure share one); generated, do not edit.",
             "switch i"]
    for i in range(len(definition.legs)):
        name, offset = leg_ik_binding(definition, i)
        args = "q, v.parameters" + ("" if offset is None else f", {offset}")
        lines.append(f"  case {i + 1}, fk = {function_name(prefix, name)}({args});")
    lines += ["  otherwise, error('%s: no leg %d', mfilename(), i);", "end", "end", ""]
    return "\n".join(lines)


def functions(texts, definition):
    """(name, text) of matlab.py's fixed functions for an asymmetric PKM, with ``leg_ik``."""
    adapted = dict(texts)
    count = adapted["solve_legs"].count(_SQUARE_CALL)
    if count != 1:
        raise RuntimeError(f"export/matlab.py solve_legs: the asymmetric adaptation expects {_SQUARE_CALL!r} once, "
                           f"found it {count} times (matlab_asymmetric.py)")
    adapted["solve_legs"] = adapted["solve_legs"].replace(_SQUARE_CALL, _LEG_CALL)
    adapted["leg_ik"] = leg_ik(definition, "pkm_X")
    return tuple(adapted.items())
