"""Base (minimal) dynamics parameters by numerical rank analysis (Gautier & Khalil 1990).

τ_s = Y p is linear in the DynPar 2 parameters p (links shared by all legs, then the platform).
Columns of Y that are linear combinations of others, Y_d = Y_b β, can be regrouped:
τ_s = Y_b (p_b + β p_d), so a model in base parameters needs only the independent columns and
the numbers p_base = p_b + β p_d. Which columns are independent depends on the structure only
(found at generation from random states, values and gravity). β depends on the values: the
generator fits it as monomials in the definition's constants and emits p_base = f(constants,
DynPar 2 values) as the generated function ``base_parameters``; the runtime evaluates that function
and never refits (a least-squares fallback remains only for a structure whose coefficients are not
monomials).

Stage: artifact-stage numerics. It evaluates generated functions (ik.py's Newton on the generated
``leg_ik``, trajectory.py's random states) and never imports the runtime Model or SymPy.
"""

from fractions import Fraction
import math

import numpy as np

from pkm_dynamics.core.checks import dependent_torsion
from pkm_dynamics.core.errors import ArtifactError, IKError, PkmDynamicsError
from pkm_dynamics.core.rotations import quaternion_to_matrix
from pkm_dynamics.definition.parameters import parameter_values, parameter_vector
from pkm_dynamics.kinematics.full_frame import full_frame_solvers
from pkm_dynamics.kinematics.ik import leg_ik_function, LegSolver
from pkm_dynamics.kinematics.tool_axis import close_loop, closed_state
from pkm_dynamics.kinematics.trajectory import random_states

RANK_TOLERANCE = 1e-9       # relative singular value below which a column adds no rank
FIT_TOLERANCE = 1e-8        # relative residual of Y_d = Y_b β that proves the regrouping exact
MAX_CONDITION = 1e6         # leg Jacobian condition above which a sampled state is skipped
CLOSURE_DRAWS = 2           # 3T2R: random states drawn per state needed (a closure may fail near home)


class GeneratedFunctions:
    """The generated functions of one model, evaluated at one value set (no runtime Model).

    The small numeric helper of the artifact stage: the generator uses it for the rank analysis of
    a module it has just generated, and the runtime falls back to it only for models whose base
    parameters have no generated regrouping function (see :func:`regrouping_function_values`).
    """

    def __init__(self, module, definition, values, names):
        self.module, self.definition, self.values = module, definition, values
        self.params = parameter_vector(names, parameter_values(definition, values))
        lin_free = [i for i, c in enumerate("xyz") if c in definition.platform_dof]
        n_t = definition.n_leg_joints
        if definition.full_frame:       # all chain joints for the last frame; the terms take J_B⁺
            self.solvers = full_frame_solvers(definition, values, MAX_CONDITION)
        else:
            self.solvers = [LegSolver(leg_ik_function(module, definition, i), self.params, leg.base_rotation,
                                      leg.base_position, leg.coupling, lin_free, n_t, i, MAX_CONDITION)
                            for i, leg in enumerate(values.legs)]
        pos = [float(x) for x in values.home_position]
        rot = [[float(x) for x in row] for row in values.home_rotation]
        seeds = [[float(x) for x in leg.ik_seed] for leg in values.legs]
        self.dependent = dependent_torsion(definition.platform_dof)
        if self.dependent:      # 3T2R: the legs fix the rotation about the tool axis at home too
            # each leg's own least-squares IK first: a seed of the definition's dimensions may be far
            # from home at another dimensioning (the closure's steps are short)
            starts = [s._newton(s.target(pos, rot), s.start(s.target(pos, rot), seed))[0]
                      for s, seed in zip(self.solvers, seeds)]
            _, self.home_rotation, self.home = close_loop(self.solvers, pos, rot, 0.0, starts)
            return
        self.home = []
        for s, seed in zip(self.solvers, seeds):
            target = s.target(pos, rot)
            self.home.append(s.solve(target, s.start(target, seed))[0])

    def regressor_samples(self, n_states, rng):
        """Stacked regressor rows (n_states·dof, n_params) at random IK-consistent states near home."""
        if self.dependent:
            return self._reduced_samples(n_states, rng)
        s = random_states(self.definition, self.values, n=n_states, rng=rng)
        rot = quaternion_to_matrix(s.quaternion)
        q_legs, b_legs = [], []
        for solver, q0 in zip(self.solvers, self.home):
            target = solver.target([s.position[:, i] for i in range(3)],
                                   [[rot[:, i, j] for j in range(3)] for i in range(3)])
            q, _, b = solver.solve_batch_inverse(target, [np.full(n_states, v) for v in q0])
            q_legs.append(q)
            b_legs.append(b)
        x = ([rot[:, i, j] for i in range(3) for j in range(3)]
             + [m[:, i] for m in (s.linear_velocity, s.angular_velocity, s.linear_acceleration,
                                  s.angular_acceleration) for i in range(3)])
        legs = (q_legs, b_legs) if self.definition.full_frame else (q_legs,)
        flat = self.module.regressor(np.sin, np.cos, np.sqrt, x, *legs, self.params)
        cols = np.array([np.broadcast_to(np.asarray(v, float), (n_states,)) for v in flat])   # (dof·np, N)
        dof = self.definition.dof
        n_par = cols.shape[0] // dof
        return cols.reshape(dof, n_par, n_states).transpose(2, 0, 1).reshape(-1, n_par)

    def _reduced_samples(self, n_states, rng):
        """3T2R: the reduced rows Y = Tᵀ Y6 at ``n_states`` random states closed as the runtime closes
        them (kinematics/tool_axis.closed_state), the regressor of τ_s = Tᵀ τ_s6 and so of the
        actuator efforts τ_a = J_s^qa⁻ᵀ τ_s. Y6's rows along the legs' constraint (the null space of
        Tᵀ) are carried by the legs' structure and reach no actuator: a regrouping of Y6 would keep
        columns that no effort distinguishes. A state whose closure fails (outside the workspace of
        this dimensioning) is replaced by another; IKError when too few close."""
        s = random_states(self.definition, self.values, n=CLOSURE_DRAWS * n_states, rng=rng)
        rot = quaternion_to_matrix(s.quaternion)
        rows, motion = [], (s.linear_velocity, s.angular_velocity, s.linear_acceleration, s.angular_acceleration)
        for k in range(len(s.position)):
            try:
                closed = closed_state(self.solvers, self.home, self.home_rotation, s.position[k], rot[k],
                                      [m[k] for m in motion])
            except PkmDynamicsError:
                continue
            y6 = self.module.regressor(math.sin, math.cos, math.sqrt, closed.x, closed.q_legs, closed.pinvs,
                                       self.params)
            rows.append(closed.rates.twist_map.T @ np.asarray(y6, float).reshape(6, -1))
            if len(rows) == n_states:
                return np.vstack(rows)
        raise IKError(f"{self.definition.name}: only {len(rows)} of {len(s.position)} random states near home close "
                      "the legs' loop at this dimensioning")


def sample_count(definition, n_params):
    return max(8, 3 * n_params // definition.dof)


def independent_columns(y, order):
    """Greedy selection of independent columns in the given preference order (scaled columns)."""
    norms = np.linalg.norm(y, axis=0)
    scale = norms.max()
    chosen = []
    for c in order:
        if norms[c] <= RANK_TOLERANCE * scale:
            continue
        trial = chosen + [c]
        sv = np.linalg.svd(y[:, trial] / norms[trial], compute_uv=False)
        if sv[-1] > RANK_TOLERANCE * sv[0] * math.sqrt(len(trial)):
            chosen = trial
    return sorted(chosen)


def regrouping(y, independent):
    """β with Y_d = Y_b β (least squares) and the relative residual that shows it is exact."""
    dependent = [c for c in range(y.shape[1]) if c not in independent]
    yb, yd = y[:, independent], y[:, dependent]
    if not dependent:
        return np.zeros((len(independent), 0)), dependent, 0.0
    beta, *_ = np.linalg.lstsq(yb, yd, rcond=None)
    resid = np.linalg.norm(yb @ beta - yd) / max(np.linalg.norm(yd), np.linalg.norm(yb), 1e-300)
    return beta, dependent, float(resid)


def base_parameter_values(module, definition, values, info, dynpar2=None):
    """p_base (name -> value) of a DynPar 3 model at ``values``, or of the DynPar 2 vector
    ``dynpar2`` (regressor order) with the regrouping of ``values``' geometry (p_base is linear in p).

    The generated ``base_parameters(C, B)`` (the symbolic regrouping, emitted by the generator) is
    evaluated when the artifact has it; only a structure whose regrouping coefficients are not
    monomials in the constants falls back to the least-squares regrouping at a few random states.
    """
    base = info["base_parameters"]
    reg, ind = info["regressor_parameters"], base["independent"]
    if dynpar2 is None:
        vals = parameter_values(definition, values)
        dynpar2 = [vals[n] for n in reg]
    p = np.array(dynpar2, dtype=float)
    if base.get("function"):
        consts = [float(values.constants[c]) for c in base["constants"]]
        out = getattr(module, base["function"])(consts, [float(v) for v in p])
        return dict(zip(ind, (float(v) for v in out)))
    funcs = GeneratedFunctions(module, definition, values, info["parameters"])
    index = {n: i for i, n in enumerate(reg)}
    y = funcs.regressor_samples(sample_count(definition, len(reg)), np.random.default_rng(0))
    beta, dependent, resid = regrouping(y, [index[n] for n in ind])
    if resid > FIT_TOLERANCE:
        raise ArtifactError(f"{definition.name}: the base-parameter regrouping of this model does not hold for "
                            f"these values (residual {resid:.2g}); generate with --parameters 2")
    return dict(zip(ind, p[[index[n] for n in ind]] + beta @ p[dependent]))


def describe_groupings(independent_names, dependent_names, beta, digits=6):
    """Readable groupings 'ZZ1 + 0.16*m2 + ...' of the base parameters (β at the given values)."""
    out = []
    for i, name in enumerate(independent_names):
        terms = [name]
        for j, d in enumerate(dependent_names):
            b = beta[i, j]
            if abs(b) > 1e-12:
                terms.append(f"{'+' if b > 0 else '-'} {abs(b):.{digits}g}*{d}")
        out.append(" ".join(terms))
    return out


def generic_gravity(rng):
    """9.81 m/s² in a random direction (no special alignment with the robot)."""
    g = rng.normal(size=3)
    return [float(v) for v in 9.81 * g / np.linalg.norm(g)]


def symbolic_groupings(functions_at, definition, reg_names, independent, n_sets=8, seed=7):
    """The regrouping as monomials in the definition's constants.

    ``functions_at(values)`` gives the :class:`GeneratedFunctions` at a value set. Each regrouping
    coefficient β_ij is sampled over random dimensionings and fitted as one monomial a·Π c_k^e_k
    (integer exponents, a rational a with a small denominator), which is what rigid-body regrouping
    produces for lengths. Returns (groupings, all_symbolic): per independent parameter a list of
    terms (dependent name, sign, Fraction a, {constant: exponent}); a coefficient that does not fit
    (a sum of terms) has ``None`` instead of a and its number at the definition's values.
    """
    index = {n: i for i, n in enumerate(reg_names)}
    ind = [index[n] for n in independent]
    consts = dict(definition.constants)
    keys = sorted(consts)
    rng = np.random.default_rng(seed)
    n_states = sample_count(definition, len(reg_names))
    # a generic gravity in every sample: with the definition's gravity (often normal to a planar
    # robot's plane) more columns are dependent and least squares picks a β valid for it only
    beta0, dependent, _ = regrouping(functions_at(definition.values(gravity=generic_gravity(rng))).regressor_samples(
        n_states, rng), ind)
    samples, logs = [], []
    # a monomial in k constants takes k + 1 exponents and a factor from at least k + 2 dimensionings
    for _ in range(max(n_sets, len(keys) + 4) if keys else 0):
        scale = np.exp(rng.normal(0.0, 0.08, size=len(keys)))
        try:
            funcs = functions_at(definition.values(constants={k: consts[k] * s for k, s in zip(keys, scale)},
                                                   gravity=generic_gravity(rng)))
            beta, _, _ = regrouping(funcs.regressor_samples(n_states, rng), ind)
        except PkmDynamicsError:       # an unreachable dimensioning: try another
            continue
        samples.append(beta)
        logs.append(np.log([consts[k] * s for k, s in zip(keys, scale)]))
    all_symbolic = True
    groupings = []
    for i in range(len(independent)):
        terms = []
        for j, d in enumerate(dependent):
            b0 = beta0[i, j]
            if abs(b0) < 1e-12:
                continue
            fit = _monomial(b0, [s[i, j] for s in samples], logs, keys, consts, Fraction)
            all_symbolic &= fit is not None
            terms.append((reg_names[d], 1 if b0 > 0 else -1) + (fit or (None, float(abs(b0)))))
        groupings.append(terms)
    return groupings, all_symbolic


def grouping_texts(independent, groupings):
    """'Izz1 + l1**2*m2 - l1**2/l2*mx2'-style texts of :func:`symbolic_groupings`' result."""
    texts = []
    for name, terms in zip(independent, groupings):
        parts = [name]
        for dep, sign, coef, exps in terms:
            text = f"{abs(exps):.6g}" if coef is None else _monomial_text(coef, exps)
            parts.append(f"{'+' if sign > 0 else '-'} {'' if text == '1' else text + '*'}{dep}")
        texts.append(" ".join(parts))
    return texts


def _monomial(b0, betas, logs, keys, consts, fraction):
    """(a, {constant: exponent}) with |β| = a·Π c^e if |β| is one monomial in the constants, else None."""
    if len(betas) < len(keys) + 2 or any(np.sign(b) != np.sign(b0) or b == 0 for b in betas):
        return None
    a_mat = np.column_stack([np.ones(len(betas))] + [np.array(logs)[:, k] for k in range(len(keys))])
    sol, *_ = np.linalg.lstsq(a_mat, np.log(np.abs(betas)), rcond=None)
    exps = np.round(sol[1:]).astype(int)
    if np.max(np.abs(sol[1:] - exps)) > 1e-6:
        return None
    c0 = np.prod([consts[k] ** e for k, e in zip(keys, exps)])
    coef = fraction(abs(b0) / c0).limit_denominator(64)
    if abs(float(coef) * c0 - abs(b0)) > 1e-9 * abs(b0):
        return None
    return coef, {k: int(e) for k, e in zip(keys, exps) if e != 0}


def _monomial_text(coef, exps):
    num = [f"{k}" if e == 1 else f"{k}**{e}" for k, e in exps.items() if e > 0]
    den = [f"{k}" if e == -1 else f"{k}**{-e}" for k, e in exps.items() if e < 0]
    head = [] if coef == 1 and num else [str(coef.numerator) if coef.denominator == 1 else f"({coef})"]
    text = "*".join(head + num) or "1"
    if den:
        text += "/" + (den[0] if len(den) == 1 else "(" + "*".join(den) + ")")
    return text
