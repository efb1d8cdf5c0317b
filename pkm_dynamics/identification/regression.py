"""The stacked actuator-space regressor and its weighted least-squares estimate.

For N samples the platform regressor Y_b (n × n_b, τ_s = Y_b p_b) becomes the actuator-space one
with J_s^qa⁻ᵀ (τ_a = J_s^qa⁻ᵀ τ_s), and per actuator i and friction kind one column is added
(Coulomb sign(q̇_a,i), viscous q̇_a,i, offset 1 in row i). The rows of all samples are stacked.

Weighted least squares (Gautier 1997): an ordinary fit gives each actuator's residual variance
σ_i², the rows of actuator i are then weighted by 1/σ_i, and the covariance of the estimate is
σ_w² (AᵀA)⁻¹ of the weighted A (σ_w² its residual variance). The data can see a parameter only if
its column is independent of the others: a rank-deficient excitation names them.
"""

from dataclasses import dataclass

import numpy as np

from pkm_dynamics.artifact.base_parameters import independent_columns
from pkm_dynamics.artifact.values_file import FRICTION_KINDS as VALUES_FILE_FRICTION_KINDS
from pkm_dynamics.core.errors import PkmDynamicsError
from pkm_dynamics.runtime.friction import friction_regressor
from pkm_dynamics.runtime.regressor import regressor_batch

FRICTION_KINDS = VALUES_FILE_FRICTION_KINDS      # the kinds a values file and a leg's friction key name
ESSENTIAL_THRESHOLD = 10.0      # %: essential parameters keep relative σ below this (Pham & Gautier)


class IdentificationError(PkmDynamicsError):
    reason = "identification"


@dataclass(frozen=True)
class Stacked:
    """Actuator-space regressor rows of N samples: ``matrix`` (N, n, n_p), ``names`` of its columns."""

    matrix: np.ndarray
    names: tuple
    efforts: np.ndarray           # (N, n) the model's τ_a at these states (its own values, no friction)
    mask: np.ndarray = None       # (N, n) rows used (None: all); see :func:`moving_rows`


@dataclass(frozen=True)
class Estimate:
    names: tuple
    values: np.ndarray
    sigma: np.ndarray
    actuator_sigma: np.ndarray    # (n,) residual σ_i of each actuator (the noise weights)
    condition: float              # of the weighted, column-scaled regressor
    dropped: tuple = ()           # names set to zero by the essential-parameter elimination
    silent: tuple = ()            # names whose columns are zero: no effect on any effort (σ inf)

    @property
    def relative_sigma(self):
        """% of |value| (inf for a zero value)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(self.values != 0, 100.0 * self.sigma / np.abs(self.values), np.inf)

    def as_dict(self):
        return dict(zip(self.names, (float(v) for v in self.values)))


def friction_names(actuators, kinds):
    return tuple(f"{a}.{k}" for k in kinds for a in actuators)


def actuator_regressor(model, states, actuator_velocities, kinds=(), data=None):
    """:class:`Stacked` of platform ``states`` (the six batch arrays) and q̇_a (N, n)."""
    y, names, result = regressor_batch(model, *states, base=True, data=data)
    jac_t = np.swapaxes(np.asarray(result.inverse_jacobian), 1, 2)
    y_a = np.linalg.solve(jac_t, y)                  # J⁻ᵀ Y_b
    columns = [y_a] + ([friction_regressor(model, actuator_velocities, kinds)[0]] if kinds else [])
    return Stacked(np.concatenate(columns, axis=2), tuple(names) + friction_names(model.actuator_names, kinds),
                   np.asarray(result.actuator_efforts))


def moving_rows(actuator_velocities, fraction):
    """(N, n) True where |q̇_a,i| ≥ ``fraction`` · max |q̇_a,i|: the rows the Coulomb model holds on
    (near a velocity reversal the actuator sticks and slips, and sign(q̇) of the filtered velocity
    is not the friction it feels), so the fit and the residuals use only these rows."""
    qd = np.abs(np.asarray(actuator_velocities, dtype=float))
    return qd >= fraction * np.max(qd, axis=0, keepdims=True)


def masked(stacked, efforts):
    """(rows (N, n, n_p), efforts (N, n)) with the unused rows zero (they then add nothing)."""
    if stacked.mask is None:
        return stacked.matrix, np.asarray(efforts, dtype=float)
    m = stacked.mask.astype(float)
    return stacked.matrix * m[..., None], np.asarray(efforts, dtype=float) * m


def silent_columns(matrix):
    """Indices of the columns that are zero on every row (e.g. a planar robot's first moments in the
    plane when gravity is normal to it: a base parameter of a generic gravity that no motion under
    this gravity shows). They do not change any effort, so they are left out, not refused."""
    flat = matrix.reshape(-1, matrix.shape[-1])
    norms = np.linalg.norm(flat, axis=0)
    return [i for i, v in enumerate(norms) if v <= 1e-12 * max(norms.max(), 1e-300)]


def unidentifiable(matrix, names):
    """Names whose columns the stacked rows cannot tell from the others (empty: full rank)."""
    flat = matrix.reshape(-1, matrix.shape[-1])
    silent = set(silent_columns(matrix))
    # R of A = QR has A's singular values on every subset of columns (Q is orthonormal): the greedy
    # rank test on the small R instead of the tall A
    r = np.linalg.qr(flat, mode="r")
    chosen = set(independent_columns(r, [i for i in range(flat.shape[1]) if i not in silent]))
    return [n for i, n in enumerate(names) if i not in chosen and i not in silent]


def condition_number(flat):
    """κ of the column-scaled stacked regressor (scaling: the units of the parameters do not count)."""
    norms = np.linalg.norm(flat, axis=0)
    sv = np.linalg.svd(flat / np.where(norms > 0, norms, 1.0), compute_uv=False)
    return float(sv[0] / sv[-1]) if sv[-1] > 0 else float("inf")


def weighted_least_squares(stacked, efforts, keep=None):
    """:class:`Estimate` of τ_a (N, n) = stacked p; ``keep``: column indices to fit (the rest 0)."""
    a_full, tau = masked(stacked, efforts)
    names = stacked.names
    counts = np.full(a_full.shape[1], float(len(a_full))) if stacked.mask is None else stacked.mask.sum(axis=0)
    missing = unidentifiable(a_full, names)
    if missing:
        raise IdentificationError(f"the excitation is rank-deficient: it cannot identify {', '.join(missing)} "
                                  "(a richer trajectory, or drop the friction kinds it does not excite)")
    silent = silent_columns(a_full)
    keep = [i for i in (range(len(names)) if keep is None else keep) if i not in silent]
    a = a_full[:, :, keep]
    n_samples, n_act, n_par = a.shape
    flat, y = a.reshape(-1, n_par), tau.reshape(-1)
    p0 = np.linalg.lstsq(flat, y, rcond=None)[0]
    dof_per_actuator = np.maximum(counts - n_par / n_act, 1.0)
    act_sigma = np.sqrt(np.sum((tau - a @ p0) ** 2, axis=0) / dof_per_actuator)
    act_sigma = np.maximum(act_sigma, 1e-12 * max(np.max(act_sigma), 1e-300))
    w = (1.0 / act_sigma)[None, :, None]
    aw, yw = (a * w).reshape(-1, n_par), (tau * w[..., 0]).reshape(-1)
    p, *_ = np.linalg.lstsq(aw, yw, rcond=None)
    resid = yw - aw @ p
    var = float(resid @ resid) / max(len(yw) - n_par, 1)
    cov = var * np.linalg.inv(aw.T @ aw)
    values, sigma = np.zeros(len(names)), np.zeros(len(names))
    values[keep], sigma[keep] = p, np.sqrt(np.maximum(np.diag(cov), 0.0))
    sigma[silent] = np.inf
    dropped = tuple(n for i, n in enumerate(names) if i not in keep and i not in silent)
    return Estimate(tuple(names), values, sigma, act_sigma, condition_number(aw), dropped,
                    tuple(names[i] for i in silent))


def essential_parameters(stacked, efforts, threshold=ESSENTIAL_THRESHOLD):
    """Backward elimination (Pham & Gautier): drop the parameter of the largest relative σ and refit
    until every remaining one has a relative σ below ``threshold`` %. Friction columns stay."""
    estimate = weighted_least_squares(stacked, efforts)
    keep = [i for i, n in enumerate(stacked.names) if n not in estimate.silent]
    friction = {i for i, n in enumerate(stacked.names) if "." in n}
    while True:
        rel = estimate.relative_sigma
        candidates = [i for i in keep if i not in friction]
        worst = max(candidates, key=lambda i: rel[i], default=None)
        if worst is None or rel[worst] <= threshold or len(candidates) == 1:
            return estimate
        keep.remove(worst)
        estimate = weighted_least_squares(stacked, efforts, keep)


def predicted_efforts(stacked, estimate):
    """τ_a (N, n) predicted by the estimate's values on these rows."""
    index = {n: i for i, n in enumerate(estimate.names)}
    p = np.array([estimate.values[index[n]] for n in stacked.names])
    return stacked.matrix @ p


def relative_rms(measured, predicted, mask=None):
    """(n,) RMS(τ − τ̂) / RMS(τ) per actuator (over the rows of ``mask``, all if None)."""
    m = np.ones(measured.shape) if mask is None else mask.astype(float)
    count = np.maximum(m.sum(axis=0), 1.0)
    err = np.sqrt(np.sum(m * (measured - predicted) ** 2, axis=0) / count)
    return err / np.maximum(np.sqrt(np.sum(m * measured ** 2, axis=0) / count), 1e-300)
