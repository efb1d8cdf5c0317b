"""Optimised periodic excitation: a Fourier series per free platform coordinate (Swevers et al. 1997)
whose coefficients minimise the condition number of the stacked base regressor (Gautier & Khalil
1992), within position, velocity and acceleration bounds, the joint and stroke limits (the model
refuses a state outside them) and a margin from the parallel singularities (κ(J_s^qa) at most
``singularity_margin`` times its value at home).

Free coordinate j (a translation of P in frame 0, or an angle of R = Rz Ry Rx R_home):

    s_j(t) = Σ_k a_jk/(k ω) sin(k ω t) − b_jk/(k ω) (cos(k ω t) − 1),   ω = 2π / T

The last harmonic's coefficients are fixed by Σ_k a_jk = 0 and Σ_k k b_jk = 0, so every period
starts and ends at home at rest (velocity and acceleration zero): the log can start from a robot
standing at home, and any number of periods can be played back to back. Each candidate is scaled
down uniformly until its samples meet the bounds, so the optimiser (SciPy Nelder–Mead) only sees
feasible trajectories.
"""

from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import minimize

from pkm_dynamics.core.checks import TWIST_AXES
from pkm_dynamics.core.errors import PkmDynamicsError
from pkm_dynamics.identification import regression as reg
from pkm_dynamics.kinematics.trajectory import _quaternions, _rotation_motion

INFEASIBLE = 1e12          # cost of a trajectory the model refuses or that comes too near a singularity


@dataclass(frozen=True)
class Bounds:
    position: tuple = (0.02, 0.08)       # m, rad: |s_j| of the translations, the angles
    velocity: tuple = (0.2, 1.0)         # m/s, rad/s
    acceleration: tuple = (2.0, 10.0)    # m/s², rad/s²
    singularity_margin: float = 10.0     # κ(J_s^qa) ≤ this × κ at home


class Fourier:
    """The periodic trajectory of coefficients (a, b), each (dof, K), at period ``period`` s."""

    def __init__(self, definition, values, period, a, b):
        self.definition, self.values, self.period = definition, values, float(period)
        self.a, self.b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)

    @classmethod
    def from_vector(cls, definition, values, period, x, harmonics):
        """Coefficients of the free ones x (2·dof·(K−1),); the last harmonic closes the period at rest."""
        dof = len(definition.platform_dof)
        free = np.asarray(x, dtype=float).reshape(2, dof, harmonics - 1)
        k = np.arange(1, harmonics)
        a = np.concatenate([free[0], -free[0].sum(axis=1, keepdims=True)], axis=1)
        b = np.concatenate([free[1], -(free[1] * k).sum(axis=1, keepdims=True) / harmonics], axis=1)
        return cls(definition, values, period, a, b)

    def scaled(self, factor):
        return Fourier(self.definition, self.values, self.period, self.a * factor, self.b * factor)

    def coordinates(self, t):
        """(s, ṡ, s̈) (N, dof) of the free coordinates at times t (N,)."""
        t = np.asarray(t, dtype=float)[:, None, None]
        k = np.arange(1, self.a.shape[1] + 1)[None, None, :]
        om = 2 * np.pi / self.period * k
        s, c = np.sin(om * t), np.cos(om * t)
        pos = np.sum(self.a / om * s - self.b / om * (c - 1.0), axis=2)
        vel = np.sum(self.a * c + self.b * s, axis=2)
        acc = np.sum(om * (-self.a * s + self.b * c), axis=2)
        return pos, vel, acc

    def states(self, t):
        """The six batch arrays (position, quaternion, v, ω, a, dω/dt) of the platform at times t."""
        s, ds, dds = self.coordinates(t)
        c, dc, ddc = (np.zeros((len(s), 6)) for _ in range(3))
        cols = [TWIST_AXES.index(ax) for ax in self.definition.platform_dof]
        c[:, cols], dc[:, cols], ddc[:, cols] = s, ds, dds
        position = np.asarray(self.values.home_position, dtype=float) + c[:, :3]
        rot, w, dw = _rotation_motion(c[:, 3:], dc[:, 3:], ddc[:, 3:], np.asarray(self.values.home_rotation, float))
        return position, _quaternions(rot, continuous=True), dc[:, :3], w, ddc[:, :3], dw

    def motion(self, definition, values, duration, rate):
        """make-bag's motion callable: (t, six arrays) at ``rate`` for ``duration`` s."""
        t = np.arange(int(np.floor(duration * rate + 1e-9)) + 1) / rate
        return (t,) + self.states(t)


def bound_scale(fourier, bounds, t):
    """The factor that takes the samples at t to the position/velocity/acceleration bounds (the tightest one)."""
    axes = fourier.definition.platform_dof
    angular = np.array([ax.startswith("r") for ax in axes])
    limits = [np.where(angular, b[1], b[0]) for b in (bounds.position, bounds.velocity, bounds.acceleration)]
    peaks = [np.max(np.abs(x), axis=0) for x in fourier.coordinates(t)]
    ratio = max(float(np.max(p / lim)) for p, lim in zip(peaks, limits))
    return 1.0 / ratio if ratio > 0 else 1.0


def excitation_cost(model, fourier, t, kinds, home_condition, bounds):
    """(κ of the stacked column-scaled regressor at t, or INFEASIBLE, the scaled trajectory)."""
    fourier = fourier.scaled(bound_scale(fourier, bounds, t))
    states = fourier.states(t)
    try:
        r = model.inverse_dynamics(*states)
        if np.max(np.linalg.cond(np.asarray(r.inverse_jacobian))) > bounds.singularity_margin * home_condition:
            return INFEASIBLE, fourier
        stacked = reg.actuator_regressor(model, states, np.asarray(r.actuator_velocities), kinds)
    except PkmDynamicsError:
        return INFEASIBLE, fourier
    seen = [i for i in range(len(stacked.names)) if i not in reg.silent_columns(stacked.matrix)]
    return reg.condition_number(stacked.matrix.reshape(-1, stacked.matrix.shape[-1])[:, seen]), fourier


@dataclass(frozen=True)
class Excitation:
    fourier: Fourier
    condition: float
    random_condition: float
    evaluations: int


def optimise_excitation(model, period, harmonics, kinds=(), bounds=Bounds(), iterations=400, samples=None, seed=0):
    """:class:`Excitation`: the optimised trajectory, its condition number and a random one's."""
    if not (harmonics >= 2 and period > 0):
        raise reg.IdentificationError("--harmonics must be >= 2 and --duration > 0")
    dof = model.dof
    n = samples or max(100, 4 * harmonics * dof)
    t = np.arange(n) * (period / n)
    home = model.inverse_dynamics(model.home_position, model.home_quaternion)
    home_condition = float(np.linalg.cond(np.asarray(home.inverse_jacobian)))
    rng = np.random.default_rng(seed)
    size = 2 * dof * (harmonics - 1)

    def cost(x):
        return excitation_cost(model, Fourier.from_vector(model.definition, model.values, period, x, harmonics),
                               t, kinds, home_condition, bounds)[0]

    x0 = rng.normal(size=size)
    random_condition = cost(x0)
    for attempt in range(40):             # a random start the model accepts; the bounds are upper bounds,
        if random_condition < INFEASIBLE:  # so every 10 failures the position bounds are halved
            break
        if attempt % 10 == 9:
            bounds = replace(bounds, position=tuple(0.5 * b for b in bounds.position))
        x0 = rng.normal(size=size)
        random_condition = cost(x0)
    opt = minimize(lambda x: np.log10(cost(x)), x0, method="Nelder-Mead",
                   options={"maxfev": int(iterations), "xatol": 1e-4, "fatol": 1e-6, "adaptive": True})
    best, fourier = excitation_cost(model, Fourier.from_vector(model.definition, model.values, period, opt.x,
                                                               harmonics), t, kinds, home_condition, bounds)
    if best >= INFEASIBLE:
        raise reg.IdentificationError(f"{model.name}: no feasible excitation found within the bounds (limits, "
                                      "singularity margin); loosen --amplitude or the margin")
    return Excitation(fourier, best, random_condition, int(opt.nfev))
