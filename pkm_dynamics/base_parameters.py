"""Base (minimal) dynamics parameters by numerical rank analysis (Gautier & Khalil 1990).

τ_s = Y p is linear in the DynPar 2 parameters p (links shared by all legs, then the platform).
Columns of Y that are linear combinations of others, Y_d = Y_b β, can be regrouped:
τ_s = Y_b (p_b + β p_d), so a model in base parameters needs only the independent columns and
the numbers p_base = p_b + β p_d. Which columns are independent depends on the structure only
(found at generation from random states, values and gravity); β depends on the values and is
computed for each value set from the regressor at a few random IK-consistent states.
"""

import math

import numpy as np

from .errors import ArtifactError

RANK_TOLERANCE = 1e-9       # relative singular value below which a column adds no rank
FIT_TOLERANCE = 1e-8        # relative residual of Y_d = Y_b β that proves the regrouping exact


def sample_regressor(model, n_states, rng):
    """Stacked regressor rows (n_states·dof, n_params) at random states near home, and p."""
    from .trajectory import random_states

    s = random_states(model.definition, model.values, n=n_states, rng=rng)
    r = model.inverse_dynamics(s.position, s.quaternion, s.linear_velocity, s.angular_velocity,
                               s.linear_acceleration, s.angular_acceleration, data=model.create_data())
    rot = r.inverse_jacobian  # noqa: F841 (evaluated above: IK ok, not singular)
    from .rotations import quaternion_to_matrix

    rmat = quaternion_to_matrix(s.quaternion)
    x = ([rmat[:, i, j] for i in range(3) for j in range(3)]
         + [m[:, i] for m in (s.linear_velocity, s.angular_velocity, s.linear_acceleration,
                              s.angular_acceleration) for i in range(3)])
    q = [np.moveaxis(r.leg_joint_positions[:, i, :], 0, -1) for i in range(r.leg_joint_positions.shape[1])]
    flat = model._module.regressor(np.sin, np.cos, np.sqrt, x, q, model._params)
    cols = np.array([np.broadcast_to(np.asarray(v, float), (n_states,)) for v in flat])   # (dof·np, N)
    n_par = cols.shape[0] // model.dof
    return cols.reshape(model.dof, n_par, n_states).transpose(2, 0, 1).reshape(-1, n_par)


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


def base_parameter_values(model, names, independent_names, rng_seed=0):
    """p_base = p_b + β p_d for the model's current values (DynPar 2 p from the definition)."""
    from .parameters import parameter_values

    index = {n: i for i, n in enumerate(names)}
    n_states = max(8, 3 * len(names) // model.dof)
    y = sample_regressor(model, n_states, np.random.default_rng(rng_seed))
    ind = [index[n] for n in independent_names]
    beta, dependent, resid = regrouping(y, ind)
    if resid > FIT_TOLERANCE:
        raise ArtifactError(f"{model.name}: the base-parameter regrouping of this model does not hold for these "
                            f"values (residual {resid:.2g}); generate with --parameters 2")
    values = parameter_values(model.definition, model.values)
    p = np.array([values[n] for n in names])
    base = p[ind] + beta @ p[dependent]
    return dict(zip(independent_names, base)), beta, [names[d] for d in dependent]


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


def symbolic_groupings(model, independent, n_sets=8, seed=7):
    """Base parameters as texts in the definition's constants, e.g. 'Izz1 + l1**2*m2'.

    Each regrouping coefficient β_ij is sampled over random dimensionings and fitted as one
    monomial a·Π c_k^e_k (integer exponents, a rational with a small denominator), which is what
    rigid-body regrouping produces for lengths; a coefficient that does not fit (a sum of terms)
    is given as its number at the definition's values. Returns (texts, all_symbolic).
    """
    from fractions import Fraction

    names = model.info["regressor_parameters"]
    index = {n: i for i, n in enumerate(names)}
    ind = [index[n] for n in independent]
    consts = dict(model.definition.constants)
    keys = sorted(consts)
    rng = np.random.default_rng(seed)
    n_states = max(8, 3 * len(names) // model.dof)
    beta0, dependent, _ = regrouping(sample_regressor(model, n_states, rng), ind)
    samples, logs = [], []
    for _ in range(n_sets if keys else 0):
        scale = np.exp(rng.normal(0.0, 0.08, size=len(keys)))
        try:
            mk = model.with_values(constants={k: consts[k] * s for k, s in zip(keys, scale)})
            beta, _, _ = regrouping(sample_regressor(mk, n_states, rng), ind)
        except Exception:       # noqa: BLE001 - an unreachable dimensioning: try another
            continue
        samples.append(beta)
        logs.append(np.log([consts[k] * s for k, s in zip(keys, scale)]))
    all_symbolic = True
    texts = []
    for i, name in enumerate(independent):
        terms = [name]
        for j, d in enumerate(dependent):
            b0 = beta0[i, j]
            if abs(b0) < 1e-12:
                continue
            coef = _monomial(b0, [s[i, j] for s in samples], logs, keys, consts, Fraction)
            if coef is None:
                all_symbolic = False
                coef = f"{abs(b0):.6g}"
            terms.append(f"{'+' if b0 > 0 else '-'} {'' if coef == '1' else coef + '*'}{names[d]}")
        texts.append(" ".join(terms))
    return texts, all_symbolic


def _monomial(b0, betas, logs, keys, consts, fraction):
    """'a*l1**2/l2'-style text of |β| if it is one monomial in the constants, else None."""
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
    num = [f"{k}" if e == 1 else f"{k}**{e}" for k, e in zip(keys, exps) if e > 0]
    den = [f"{k}" if e == -1 else f"{k}**{-e}" for k, e in zip(keys, exps) if e < 0]
    head = [] if coef == 1 and num else [str(coef.numerator) if coef.denominator == 1 else f"({coef})"]
    text = "*".join(head + num) or "1"
    if den:
        text += "/" + (den[0] if len(den) == 1 else "(" + "*".join(den) + ")")
    return text
