"""Runtime: load a precompiled model and evaluate inverse dynamics (no SymPy, no rclpy).

Model/Data split as in Pinocchio:

- a :class:`Model` holds the compiled functions, one set of values, the assembly mode fixed at
  home and the (immutable) C evaluator handle. It never changes after construction (setting an
  attribute raises) and may be shared by any number of threads; :meth:`Model.with_values` and
  :meth:`Model.with_payload` return new models.
- a :class:`Data` (``model.create_data()``) holds everything a call writes: the IK warm start (the
  last good solution, never a solution of another assembly mode or of a refused state) and every
  scratch buffer, including the C evaluator's input/output buffers. One Data per thread/stream.

Every evaluation takes ``data=None``: None uses the model's default Data ``model.data``, which is
convenient for one stream but NOT thread-safe (two threads using it race on its warm start and
buffers); pass your own Data per thread.

Conventions (docs/robot-definition.md): SI units; frame 0 = robot base; the pose is the position
of the platform origin P in frame 0 and the orientation of P in frame 0 as a unit quaternion
(x, y, z, w); the twist is [v; ω], the linear velocity of P and the angular velocity, both in
frame 0 (never Euler rates); the acceleration is [dv/dt; dω/dt] in frame 0. With s the free
coordinates (``platform_dof``) the model evaluates (Job 2018, Studienarbeit, Leibniz Universität
Hannover, eq. 3.48–3.54)

    τ_s = M(x) ṡ' + c(x, ṡ) + g(x)             platform wrench [F; M about P] in frame 0, free rows
    q̇_a = J_s^qa ṡ,   τ_a = J_s^qa⁻ᵀ τ_s        actuator velocities and efforts
"""

import functools
import math
import warnings
from dataclasses import dataclass

import numpy as np

from pkm_dynamics.core.errors import (ArtifactError, DefinitionError, PkmDynamicsError,
                                      SingularityError, StateError)
from pkm_dynamics.runtime import native
from pkm_dynamics.kinematics.ik import (IK_TOLERANCE, MAX_ITERATIONS, MAX_STEP, PLANE_TOLERANCE,
                                        LegSolver)
from pkm_dynamics.definition.parameters import (combine_payload, leg_offset, parameter_values,
                                                parameter_vector)
from pkm_dynamics.core.rotations import (QUATERNION_TOLERANCE, matrix_to_quaternion,
                                         quaternion_rows, quaternion_to_matrix)

__all__ = ["Model", "Data", "InverseDynamicsResult", "PreparedBatch", "QUATERNION_TOLERANCE",
           "DOF_TOLERANCE", "MAX_CONDITION"]

DOF_TOLERANCE = 1e-9          # allowed violation of the reduced-DOF rules (robot-definition.md)
MAX_CONDITION = 1e6           # κ₁ of a leg Jacobian or of J_s^qa above this is a singularity


@dataclass
class InverseDynamicsResult:
    actuator_efforts: np.ndarray       # (n,) or (N, n): τ_a, N·m / N
    platform_wrench: np.ndarray        # (dof,) τ_s, free rows of [F; M about P] in frame 0
    leg_joint_positions: np.ndarray    # (n_legs, n_leg_joints) or (N, ...)
    leg_joint_velocities: np.ndarray
    leg_joint_accelerations: np.ndarray
    actuator_positions: np.ndarray
    actuator_velocities: np.ndarray
    actuator_accelerations: np.ndarray
    inverse_jacobian: np.ndarray       # J_s^qa (n, n): q̇_a = J ṡ


@dataclass(frozen=True)
class PreparedBatch:
    """N platform states checked and converted once by :meth:`Model.prepare_batch` (read-only arrays)."""

    structure_sha256: str
    position: np.ndarray       # (N, 3) m
    rotation: np.ndarray       # (N, 3, 3) from the normalised quaternions
    motion: tuple              # linear/angular velocity, linear/angular acceleration, (N, 3) each
    fixed_ranges: tuple        # (axis, min, max) of each position coordinate that is not free


class Data:
    """Per-caller workspace of one :class:`Model`: the IK warm start and every scratch buffer.

    ``q``: the warm start, the leg joints of the last good solution (list per leg). ``reset()``
    goes back to the home solution. ``out``: the flat result of the last stream call (layout
    ``model.out_layout``). A Data belongs to the model that created it (same values); use one
    per thread.
    """

    def __init__(self, model):
        self.home = [list(q) for q in model._home_solution]
        self._nt = model._n_t
        self._ws = model._native.workspace(self.home) if model._native is not None else None
        self._q = [list(q) for q in self.home]
        self.out = self._ws.out_array if self._ws is not None else np.zeros(model.out_size)

    @property
    def q(self):
        if self._ws is None:
            return [list(v) for v in self._q]
        flat, nt = self._ws.q[:], self._nt
        return [flat[i * nt:(i + 1) * nt] for i in range(len(flat) // nt)]

    @q.setter
    def q(self, q_legs):
        if self._ws is None:
            self._q = [list(v) for v in q_legs]
        else:
            self._ws.q[:] = [float(v) for q in q_legs for v in q]

    def reset(self):
        self.q = self.home


class Model:
    """A compiled PKM model with one set of values; immutable and shareable across threads.

    Attributes: ``name``, ``dof`` (n), ``platform_dof``, ``actuator_names``, ``actuator_types``,
    ``home_position`` (3,), ``home_quaternion`` (4,), ``values``, ``structure_sha256``,
    ``values_sha256``, ``backend`` ('c' or 'python'), ``backend_reason`` (None for 'c', else why
    the NumPy fallback runs), ``out_size`` and ``out_layout`` (the flat stream result), ``data``
    (the default Data, not thread-safe).
    """

    def __init__(self, definition, info, module, values, model_path, max_condition=MAX_CONDITION, backend="auto",
                 _overrides=None, _library=None):
        self.definition, self.info, self._module = definition, info, module
        self._overrides = dict(_overrides or {})
        self.values, self.model_path, self.max_condition = values, model_path, float(max_condition)
        if info.get("folded_values") and values.sha256() != info["values_sha256"]:
            raise ArtifactError(f"{model_path}: this model has its values folded in (--fold-values); other "
                                "values need the regular model (generate without --fold-values)")
        self.name, self.dof = definition.name, definition.dof
        self.platform_dof = tuple(definition.platform_dof)
        self.actuator_names = list(definition.actuator_names)
        self.actuator_types = list(info["actuator_types"])
        self.structure_sha256 = info["structure_sha256"]
        self._params = parameter_vector(info["parameters"], parameter_values(definition, values))
        self._active = [leg.active_joint - 1 for leg in definition.legs]
        self._n_t = definition.n_leg_joints
        self.out_layout = _out_layout(self.dof, len(definition.legs), self._n_t)
        self.out_size = self.out_layout["leg_joint_positions"].stop
        free = set(self.platform_dof)
        self._lin_free = [i for i, c in enumerate("xyz") if c in free]
        self._ang_free = [i for i, c in enumerate(("rx", "ry", "rz")) if c in free]
        self._twist_index = [9 + i for i in self._lin_free] + [12 + i for i in self._ang_free]
        chain = values.chain[:self._n_t]
        limits = list(getattr(values, "limits", ()) or ())[:self._n_t] or None
        self._solvers = [LegSolver(module.leg_ik, self._params, leg.base_rotation, leg.base_position,
                                   leg.coupling, self._lin_free, self._n_t, i, self.max_condition, chain, limits)
                         for i, leg in enumerate(values.legs)]
        self.home_position = np.array(values.home_position, dtype=float)
        self.home_quaternion = matrix_to_quaternion(values.home_rotation)
        self._check_home_rules()
        geometry = native.geometry_vector(self._solvers, self._n_t)     # its home is written by _solve_home
        lib, self.backend_reason = self._library(backend, len(geometry), _library)
        self._home_solution, self._solvers, geometry = self._solve_home(lib, geometry)
        self._native = None       # the DynPar 3 fit below evaluates on the NumPy module
        self.base_parameters = None
        if info.get("parameter_form") == 3:     # DynPar 3: p_base from the generated regrouping function
            from pkm_dynamics.artifact.base_parameters import base_parameter_values

            base = base_parameter_values(module, definition, values, info)
            vals = parameter_values(definition, values)
            vals.update({n: 0.0 for n in info["base_parameters"]["dependent"]})
            vals.update(base)
            self._params = parameter_vector(info["parameters"], vals)
            for s in self._solvers:
                s.params = self._params
            self.base_parameters = base
        if lib is not None:
            self._native = native.NativeEvaluator(lib, self._params, geometry, self._options(), self.dof,
                                                  len(self._solvers), self._n_t, self._solvers)
        self.backend = "c" if self._native else "python"
        self._backend_choice = backend
        self.data = Data(self)
        self._frozen = True

    @functools.cached_property
    def values_sha256(self):
        """sha256 of the values (Values.sha256), computed on first use: a design of a sweep never needs it."""
        return self.values.sha256()

    def __setattr__(self, name, value):
        if self.__dict__.get("_frozen"):
            raise AttributeError(f"a Model is immutable (tried to set {name!r}); use with_values/with_payload "
                                 "for other values and a Data (create_data) for per-call state")
        object.__setattr__(self, name, value)

    # ---- construction helpers -------------------------------------------------------------
    def _library(self, backend, g_size, library=None):
        """(C library or None, reason for the NumPy fallback or None); never silent. ``library``: the C
        library another model of this artifact loaded (with_values), instead of looking it up (the
        layout check runs either way)."""
        if backend not in ("auto", "c", "python"):
            raise ValueError(f"backend must be 'auto', 'c' or 'python', got {backend!r}")
        if backend == "python":
            return None, "backend='python' requested"
        lib, reason = (library, None) if library is not None else native.load_library(self.model_path,
                                                                                       self.info.get("c_library"))
        reason = reason or native.layout_mismatch(lib, self.out_size, g_size)
        if reason:
            if backend == "c":
                raise ArtifactError(f"{self.model_path}: backend='c' is not available: {reason}")
            warnings.warn(f"pkm_dynamics model {self.name}: using the NumPy fallback backend ({reason})",
                          native.FallbackWarning, stacklevel=4)
            return None, reason
        return lib, None

    def _options(self):
        """opts[] of the C evaluator (generator/c_kernel.py OPTIONS)."""
        return IK_TOLERANCE, PLANE_TOLERANCE, MAX_ITERATIONS, MAX_STEP, self.max_condition

    def _check_home_rules(self):
        r = self.values.home_rotation
        # np.allclose(r, I, atol=DOF_TOLERANCE) on the 9 floats (|r - I| <= atol + 1e-5 |I|; NaN fails)
        if not self._ang_free and not all(abs(float(r[i, j]) - (i == j)) <= DOF_TOLERANCE + 1e-5 * (i == j)
                                          for i in range(3) for j in range(3)):
            raise DefinitionError(["home.euler: the platform cannot rotate (platform_dof), so home must be "
                                   "without rotation"], self.definition.source)
        if self._ang_free == [2] and not abs(r[2, 2] - 1) < DOF_TOLERANCE:
            raise DefinitionError(["home.euler: only rotation about z is free, home rotates about x/y"],
                                  self.definition.source)

    def _solve_home(self, lib, geometry):
        """(home solution per leg, the solvers with its assembly mode fixed, the C evaluator's G or None);
        ``geometry``: native.geometry_vector of the solvers before home.

        The home IK from ``ik_seed``: Newton, the plane check, any leg condition, then the limits.
        With the C library its ``pkm_home`` solves it (and writes G), without it the Python solvers
        do; the same steps in the same order, so the same verdict and, up to the last bits of the
        solution, the same home (the branch signatures, which fix the assembly mode, are equal:
        test/test_home_native.py). Every model of one backend takes the same path, so the designs of
        a sweep give the plain with_values' numbers bit for bit.
        """
        pos = [float(x) for x in self.home_position]
        rot = [[float(x) for x in row] for row in self.values.home_rotation]
        seeds = [[float(x) for x in leg.ik_seed] for leg in self.values.legs]
        if lib is None:
            sol = self._home_ik(pos, rot, seeds)
            return sol, [s.with_home(q) for s, q in zip(self._solvers, sol)], None
        status, info, g, sol, branch = native.solve_home(lib, self._params, geometry, self._options(), rot, pos, seeds)
        if status:
            try:
                native.raise_status(status, info, self._solvers)
            except PkmDynamicsError as exc:
                raise self._home_error(max(int(info[0]), 0), exc) from None
        return sol, [s.with_home(q, b) for s, q, b in zip(self._solvers, sol, branch)], g

    def _home_ik(self, pos, rot, seeds):
        """The Python home IK (see _solve_home): every leg, then the limits (the C kernel's order)."""
        sol = []
        for i, (s, seed) in enumerate(zip(self._solvers, seeds)):
            limit, s.max_condition = s.max_condition, math.inf   # home may be checked against any threshold
            try:
                sol.append(s.solve(s.target(pos, rot), seed)[0])
            except PkmDynamicsError as exc:
                raise self._home_error(i, exc) from None
            finally:
                s.max_condition = limit
        for i, (s, q) in enumerate(zip(self._solvers, sol)):
            try:
                s.check_limits(q)
            except PkmDynamicsError as exc:
                raise self._home_error(i, exc) from None
        return sol

    def _home_error(self, leg, exc):
        return DefinitionError([f"legs[{leg}].ik_seed: Newton from the seed does not reach home ({exc})"],
                               self.definition.source)

    def with_values(self, constants=None, platform=None, links=None, gravity=None):
        """A new Model: the same compiled code with other values (a dimensioning, masses, gravity).

        Overrides apply on top of this model's values: ``constants`` {name: number} merge by name;
        ``platform`` ({mass, com, inertia}, any subset; CoM in frame P, inertia [xx, yy, zz, xy, xz,
        yz] about the CoM), ``links`` (a list of such, None keeps a link) and ``gravity`` (3 numbers,
        m/s², frame 0) replace what they name. This model is unchanged; no regeneration.
        """
        merged = dict(self._overrides)
        if constants:
            merged["constants"] = {**merged.get("constants", {}), **constants}
        if platform is not None:
            merged["platform"] = platform
        if links is not None:
            merged["links"] = links
        if gravity is not None:
            merged["gravity"] = gravity
        values = self.definition.values(**merged)
        return Model(self.definition, self.info, self._module, values, self.model_path, self.max_condition,
                     self._backend_choice, _overrides=merged, _library=self._native.lib if self._native else None)

    def with_payload(self, mass, com=(0.0, 0.0, 0.0), inertia=(0.0,) * 6):
        """A new Model with a payload rigidly attached to the platform.

        ``mass`` kg (>= 0), ``com`` (3,) m in frame P, ``inertia`` [xx, yy, zz, xy, xz, yz] kg·m²
        (or 3x3) about the payload's CoM in frame P. Platform and payload are combined into one
        body (Steiner); this model is unchanged.
        """
        if not (math.isfinite(mass) and mass >= 0):
            raise StateError(f"payload mass must be finite and >= 0, got {mass}")
        com_a, inertia_a = np.asarray(com, dtype=float), np.asarray(inertia, dtype=float)
        if com_a.shape != (3,) or inertia_a.shape not in ((6,), (3, 3)) or not (
                np.all(np.isfinite(com_a)) and np.all(np.isfinite(inertia_a))):
            raise StateError(f"payload com must be 3 finite numbers and inertia 6 ([xx, yy, zz, xy, xz, yz]) or 3x3, "
                             f"got com {_brief(com)}, inertia {_brief(inertia)}")
        if mass == 0:
            return self.with_values()
        return self.with_values(platform=combine_payload(self.values.platform, float(mass), com, inertia))

    def create_data(self):
        """A new :class:`Data` (warm start at the home solution, own buffers) for one thread/stream."""
        return Data(self)

    def prepare_batch(self, position, quaternion_xyzw, linear_velocity, angular_velocity, linear_acceleration,
                      angular_acceleration):
        """A :class:`PreparedBatch` of N states for :meth:`inverse_dynamics_prepared` of this model and of
        every model of the same structure (``with_values``/``with_payload``: the designs of a sweep).

        Arguments as for a batch of :meth:`inverse_dynamics` ((N, 3), (N, 4), (N, 3) ...). What that
        call checks and converts that does not depend on the values is done here, once: shapes,
        NaN/inf, unit quaternions (normalised, to rotation matrices), the DOF rules on the motion and
        the rotation; the same StateError as inverse_dynamics if one fails.
        """
        raw = (position, quaternion_xyzw, linear_velocity, angular_velocity, linear_acceleration, angular_acceleration)
        arrays = [np.array(_array(x, w, n)) for x, w, n in zip(raw, _WIDTHS, _INPUT_NAMES)]   # own copies
        if any(a.ndim != 2 for a in arrays) or len({a.shape[0] for a in arrays}) != 1:
            raise StateError("prepare_batch: inputs must all be batches ((N, 3), (N, 4)) of the same length N")
        pos, rot, motion = arrays[0], self._rotation(arrays[1]), tuple(arrays[2:])
        fixed = [i for i in range(3) if i not in self._lin_free]
        at_home = pos.copy()
        at_home[:, fixed] = self.home_position[fixed]      # the values' rule is checked per model (below)
        self._check_dof(at_home, rot, motion)
        for a in (pos, rot) + motion:
            a.flags.writeable = False
        ranges = tuple((i, pos[:, i].min(), pos[:, i].max()) for i in fixed) if len(pos) else ()
        return PreparedBatch(self.structure_sha256, pos, rot, motion, ranges)

    def inverse_dynamics_prepared(self, batch, data=None):
        """:meth:`inverse_dynamics` of the states of ``batch`` (:meth:`prepare_batch`): the same result,
        numbers and exceptions, without checking and converting the states again. The one rule that
        depends on the values, a coordinate that is not free stays at this model's home, is checked
        here from the batch's ranges (an O(1) test; a violation gives inverse_dynamics' StateError
        naming the first state)."""
        if not isinstance(batch, PreparedBatch) or batch.structure_sha256 != self.structure_sha256:
            raise StateError(f"inverse_dynamics_prepared: expected a PreparedBatch of structure "
                             f"{self.structure_sha256[:16]} (Model.prepare_batch of a model of this structure)")
        home = self.home_position
        # max_k |p_k - h| > tol exactly when the rounded differences of the extremes exceed it (rounding is monotone)
        if any(max(hi - home[i], home[i] - lo) > DOF_TOLERANCE for i, lo, hi in batch.fixed_ranges):
            self._check_dof(batch.position, batch.rotation, batch.motion)
        return self._evaluate_batch(batch.position, batch.rotation, batch.motion, self.data if data is None else data)

    # ---- evaluation -----------------------------------------------------------------------
    def inverse_dynamics(self, position, quaternion_xyzw, linear_velocity=(0, 0, 0), angular_velocity=(0, 0, 0),
                         linear_acceleration=(0, 0, 0), angular_acceleration=(0, 0, 0), data=None):
        """Inverse dynamics of one state or a batch: τ_a = J_s^qa⁻ᵀ τ_s, τ_s = M ṡ' + c + g.

        Arguments (SI, frame 0 = base):
            position: (3,) or (N, 3) m, origin of the platform frame P in frame 0.
            quaternion_xyzw: (4,) or (N, 4), orientation of P in frame 0 (x, y, z, w); a norm off
                unit by more than QUATERNION_TOLERANCE is a StateError, within it q is normalised.
            linear_velocity: (3,) m/s, velocity of the origin of P in frame 0.
            angular_velocity: (3,) rad/s, ω of P in frame 0 (not Euler-angle rates).
            linear_acceleration: (3,) m/s², d/dt of linear_velocity (gravity is added by the model).
            angular_acceleration: (3,) rad/s², dω/dt in frame 0.
            data: the :class:`Data` to use (warm start, buffers); None = ``model.data`` (not thread-safe).
        Components that are not in ``platform_dof`` must be 0 (or home) within DOF_TOLERANCE.

        Returns an :class:`InverseDynamicsResult`: actuator_efforts τ_a (n,) N·m/N in leg order;
        platform_wrench τ_s (n,) [F; M about P] in frame 0, free rows in the order x y z rx ry rz;
        leg_joint_positions/velocities/accelerations (n_legs, n_leg_joints); actuator_positions,
        velocities (J_s^qa ṡ) and accelerations (n,); inverse_jacobian J_s^qa (n, n). A batch gives
        a leading axis N, warm-started along the batch.

        Raises StateError (bad shape, NaN/inf, non-unit quaternion, DOF violation, a non-finite
        intermediate or result), IKError (outside the workspace or the joint limits, or reachable
        only in another assembly mode), SingularityError (κ₁ of a leg Jacobian or of J_s^qa above
        max_condition). On any error ``data`` keeps its last good solution.
        """
        data = self.data if data is None else data
        raw = (position, quaternion_xyzw, linear_velocity, angular_velocity, linear_acceleration, angular_acceleration)
        if np.ndim(position) == 1:
            flat = self._evaluate_flat(data, _state_floats(raw))
            return self._result_single(flat.copy())
        arrays = [_array(x, w, n) for x, w, n in zip(raw, _WIDTHS, _INPUT_NAMES)]
        if any(a.ndim != 2 for a in arrays) or len({a.shape[0] for a in arrays}) != 1:
            raise StateError("inputs must all be single states ((3,), (4,)) or all batches of the same length N")
        rot = self._rotation(arrays[1])
        self._check_dof(arrays[0], rot, arrays[2:])
        return self._evaluate_batch(arrays[0], rot, arrays[2:], data)

    def inverse_dynamics_into(self, data, out, position, quaternion_xyzw, linear_velocity, angular_velocity,
                              linear_acceleration, angular_acceleration):
        """Stream entry point: one state into the preallocated ``out``; returns ``out``.

        Same arguments, validation, equations and exceptions as :meth:`inverse_dynamics` for one
        state (flat sequences of 3 or 4 floats), but the result is written into ``out``, a float64
        NumPy array of shape (``model.out_size``,), with the layout ``model.out_layout``
        (name -> slice), efforts first:

            [τ_a (n) | q_a actuator positions (n) | q̇_a = J_s^qa ṡ (n) | τ_s (n) |
             q̇ of the leg joints (n_legs·n_t, leg-major) | q̈ of the leg joints (n_legs·n_t) |
             J_s^qa (n·n, row-major) | q of the leg joints (n_legs·n_t)]

        ``data`` is required (one per thread). No result object is built; with the C backend the
        only per-call allocations are the validated input list and the rotation rows (the C call
        writes into the Data's buffers, which are copied into ``out``). On an error ``out`` and the
        warm start are unchanged.
        """
        if not (isinstance(out, np.ndarray) and out.dtype == np.float64 and out.shape == (self.out_size,)):
            raise StateError(f"out: expected a float64 NumPy array of shape ({self.out_size},), got "
                             f"{type(out).__name__} {getattr(out, 'shape', '')}")
        out[:] = self._evaluate_flat(data, _state_floats((position, quaternion_xyzw, linear_velocity, angular_velocity,
                                                          linear_acceleration, angular_acceleration)))
        return out

    def _evaluate_flat(self, data, vals):
        """One validated state (19 floats: position, quaternion, v, ω, a, ω̇) -> the flat result (data's
        buffer, layout out_layout)."""
        pos, rot = vals[:3], _quaternion_rotation(vals[3:7])
        self._check_dof_one(pos, rot, (vals[7:10], vals[10:13], vals[13:16], vals[16:19]))
        ws = data._ws
        if ws is not None:
            native.pack_state(ws.state, 0, *rot[0], *rot[1], *rot[2], *vals[7:], *pos)
            self._native.evaluate(ws)
            return ws.out_array
        x = [*rot[0], *rot[1], *rot[2], *vals[7:]]
        data.out[:] = self._evaluate_python(data, pos, rot, x)
        return data.out

    def _evaluate_python(self, data, pos, rot, x):
        """The NumPy/Python fallback of pkm_evaluate (same checks, same order, same layout)."""
        legs = [s.solve_inverse(s.target(pos, rot), q0) for s, q0 in zip(self._solvers, data._q)]
        q_legs, b_inv = [q for q, _, _ in legs], [bi for _, _, bi in legs]
        f, n = self._module, self.dof
        try:
            pw = f.platform_wrench(math.sin, math.cos, math.sqrt, x, q_legs, b_inv, self._params)
            jinv = np.array(f.inverse_jacobian(math.sin, math.cos, math.sqrt, x, q_legs, b_inv, self._params),
                            dtype=float).reshape(n, n)
        except (OverflowError, ZeroDivisionError, ValueError):
            raise StateError(native.NON_FINITE) from None
        with np.errstate(all="ignore"):
            pw = np.array(pw, dtype=float)
            efforts = self._solve_efforts(jinv, pw[:n])
            for s, q in zip(self._solvers, q_legs):
                s.check_limits(q)
            twist = np.array([x[i] for i in self._twist_index])
            flat = np.concatenate([efforts, [q[a] for q, a in zip(q_legs, self._active)], jinv @ twist, pw,
                                   jinv.ravel(), [v for q in q_legs for v in q]])
        if not np.all(np.isfinite(flat)):
            raise StateError(native.NON_FINITE)
        data._q = q_legs
        return flat

    def _result_single(self, flat):
        lay, nl, nt = self.out_layout, len(self._solvers), self._n_t
        return InverseDynamicsResult(
            actuator_efforts=flat[lay["actuator_efforts"]], platform_wrench=flat[lay["platform_wrench"]],
            leg_joint_positions=flat[lay["leg_joint_positions"]].reshape(nl, nt),
            leg_joint_velocities=flat[lay["leg_joint_velocities"]].reshape(nl, nt),
            leg_joint_accelerations=flat[lay["leg_joint_accelerations"]].reshape(nl, nt),
            actuator_positions=flat[lay["actuator_positions"]], actuator_velocities=flat[lay["actuator_velocities"]],
            actuator_accelerations=flat[lay["leg_joint_accelerations"]].reshape(nl, nt)[np.arange(nl), self._active],
            inverse_jacobian=flat[lay["inverse_jacobian"]].reshape(self.dof, self.dof))

    def _result_batch(self, flat):
        """Results of (N, out_size) rows."""
        lay, nl, nt, n = self.out_layout, len(self._solvers), self._n_t, self.dof
        m = flat.shape[0]
        qdd = flat[:, lay["leg_joint_accelerations"]].reshape(m, nl, nt)
        return InverseDynamicsResult(
            actuator_efforts=flat[:, lay["actuator_efforts"]], platform_wrench=flat[:, lay["platform_wrench"]],
            leg_joint_positions=flat[:, lay["leg_joint_positions"]].reshape(m, nl, nt),
            leg_joint_velocities=flat[:, lay["leg_joint_velocities"]].reshape(m, nl, nt),
            leg_joint_accelerations=qdd,
            actuator_positions=flat[:, lay["actuator_positions"]], actuator_velocities=flat[:, lay["actuator_velocities"]],
            actuator_accelerations=qdd[:, np.arange(nl), self._active],
            inverse_jacobian=flat[:, lay["inverse_jacobian"]].reshape(m, n, n))
    def _rotation(self, quat):
        norm = np.linalg.norm(quat, axis=-1)
        bad = np.atleast_1d(np.abs(norm - 1.0) > QUATERNION_TOLERANCE)
        if np.any(bad):
            k = int(np.argmax(bad))
            raise StateError(f"{_state(quat, k)}quaternion is not a unit quaternion (norm "
                             f"{float(np.atleast_1d(norm)[k]):.9g}, tolerance {QUATERNION_TOLERANCE})")
        return quaternion_to_matrix(quat / norm[..., None])

    def _check_dof(self, pos, rot, motion):
        """Reduced-DOF rules for arrays (batches name the first offending state)."""
        home = self.home_position
        pos2 = np.atleast_2d(pos)
        for i, c in enumerate("xyz"):
            if i not in self._lin_free:
                dev = np.abs(pos2[:, i] - home[i])
                if np.any(dev > DOF_TOLERANCE):
                    k = int(np.argmax(dev > DOF_TOLERANCE))
                    raise StateError(f"{_state(pos, k)}position.{c} = {pos2[k, i]:.9g} violates the platform DOF "
                                     f"{list(self.platform_dof)}: it is fixed at home {home[i]:.9g}")
        for k_vec, (vec, name) in enumerate(zip(motion, _INPUT_NAMES[2:])):
            free = self._lin_free if k_vec % 2 == 0 else self._ang_free
            vec2 = np.atleast_2d(vec)
            for i in range(3):
                if i not in free and np.any(np.abs(vec2[:, i]) > DOF_TOLERANCE):
                    k = int(np.argmax(np.abs(vec2[:, i]) > DOF_TOLERANCE))
                    raise StateError(f"{_state(vec, k)}{name}.{'xyz'[i]} = {vec2[k, i]:.9g} must be 0 for platform "
                                     f"DOF {list(self.platform_dof)}")
        if len(self._ang_free) < 3:
            rot3 = rot.reshape(-1, 3, 3)
            if not self._ang_free:
                dev = np.abs(rot3 - np.eye(3)).reshape(len(rot3), -1).max(axis=1)
            else:   # only rz free: R must be a rotation about z
                dev = np.abs(rot3[:, 2, :] - np.array([0.0, 0.0, 1.0])).max(axis=1)
            if np.any(dev > DOF_TOLERANCE):
                k = int(np.argmax(dev > DOF_TOLERANCE))
                raise StateError(f"{_state(pos, k)}orientation rotates about an axis that is not free (platform DOF "
                                 f"{list(self.platform_dof)}; deviation {dev[k]:.3g})")

    def _check_dof_one(self, pos, rot, motion):
        if len(self._lin_free) == 3 and len(self._ang_free) == 3:
            return                  # 3T3R: nothing is fixed
        home = self.home_position
        for i in range(3):
            if i not in self._lin_free and abs(pos[i] - home[i]) > DOF_TOLERANCE:
                raise StateError(f"position.{'xyz'[i]} = {pos[i]:.9g} violates the platform DOF "
                                 f"{list(self.platform_dof)}: it is fixed at home {home[i]:.9g}")
        for k, vec in enumerate(motion):
            free = self._lin_free if k % 2 == 0 else self._ang_free
            for i in range(3):
                if i not in free and abs(vec[i]) > DOF_TOLERANCE:
                    raise StateError(f"{_INPUT_NAMES[2 + k]}.{'xyz'[i]} = {vec[i]:.9g} must be 0 for platform DOF "
                                     f"{list(self.platform_dof)}")
        if len(self._ang_free) < 3:
            ref = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
            rows = range(3) if not self._ang_free else (2,)
            dev = max(abs(rot[i][j] - ref[i][j]) for i in rows for j in range(3))
            if dev > DOF_TOLERANCE:
                raise StateError(f"orientation rotates about an axis that is not free (platform DOF "
                                 f"{list(self.platform_dof)}; deviation {dev:.3g})")

    def _solve_efforts(self, jinv, tau_s):
        """τ_a = J⁻ᵀ τ_s, refusing a singular J_s^qa (κ₁ = ‖J‖₁‖J⁻¹‖₁ above max_condition)."""
        with np.errstate(all="ignore"):
            try:
                inv = np.linalg.inv(jinv)
            except np.linalg.LinAlgError:
                inv = np.full_like(jinv, np.inf)
            kappa = np.abs(jinv).sum(axis=-2).max(axis=-1) * np.abs(inv).sum(axis=-2).max(axis=-1)
        if np.any(~(kappa <= self.max_condition)):
            k = "" if kappa.ndim == 0 else f"state {int(np.argmax(~(kappa <= self.max_condition)))}: "
            raise SingularityError(f"{k}inverse Jacobian J_s^qa is singular or ill-conditioned (condition "
                                   f"{float(np.max(kappa)):.3g} > {self.max_condition:.3g}): parallel singularity")
        return np.matmul(np.swapaxes(inv, -1, -2), tau_s[..., None])[..., 0]

    def _evaluate_batch(self, pos, rot, motion, data):
        x = np.concatenate([rot.reshape(-1, 9)] + list(motion), axis=1)
        if self._native is not None:
            flat, q_last = self._native.evaluate_batch(x, pos, data.q)
        else:
            flat, q_last = self._evaluate_batch_python(pos, rot, x, data)
        data.q = q_last
        return self._result_batch(flat)

    def _evaluate_batch_python(self, pos, rot, x, data):
        """(N, out_size) rows of the NumPy fallback, every state started from data's warm start."""
        f, n, m = self._module, self.dof, pos.shape[0]
        q_legs, b_inv = [], []
        for s, q0 in zip(self._solvers, data._q):
            target = s.target([pos[:, i] for i in range(3)], [[rot[:, i, j] for j in range(3)] for i in range(3)])
            q, _, bi = s.solve_batch_inverse(target, [np.full(m, v) for v in q0])
            q_legs.append(q)
            b_inv.append(bi)
        cols = [x[:, k] for k in range(21)]

        def rows(values):
            return np.stack([np.broadcast_to(np.asarray(v, float), (m,)) for v in values], axis=1)

        with np.errstate(all="ignore"):
            pw = rows(f.platform_wrench(np.sin, np.cos, np.sqrt, cols, q_legs, b_inv, self._params))
            jinv = rows(f.inverse_jacobian(np.sin, np.cos, np.sqrt, cols, q_legs, b_inv, self._params)
                        ).reshape(m, n, n)
            efforts = self._solve_efforts(jinv, pw[:, :n])
            for s, q in zip(self._solvers, q_legs):
                s.check_limits_batch(q)
            q_flat = rows([v for q in q_legs for v in q])
            q_a = q_flat[:, [i * self._n_t + a for i, a in enumerate(self._active)]]
            qd_a = np.matmul(jinv, x[:, self._twist_index][..., None])[..., 0]
            flat = np.concatenate([efforts, q_a, qd_a, pw, jinv.reshape(m, -1), q_flat], axis=1)
        finite = np.all(np.isfinite(flat), axis=1)
        if not np.all(finite):
            raise StateError(f"state {int(np.argmin(finite))}: {native.NON_FINITE}")
        return flat, [q_flat[-1, i * self._n_t:(i + 1) * self._n_t].tolist() for i in range(len(q_legs))]

    def _solve_legs(self, pos, rot, data):
        """Leg IK of one state (floats) from data's warm start; data.q updated on success."""
        q_legs = [s.solve(s.target(pos, rot), q0)[0] for s, q0 in zip(self._solvers, data.q)]
        for s, q in zip(self._solvers, q_legs):
            s.check_limits(q)
        data.q = q_legs
        return q_legs

    def dynamics_terms(self, position, quaternion_xyzw, linear_velocity=(0, 0, 0), angular_velocity=(0, 0, 0),
                       data=None):
        """(M, c, g) in quasi-coordinates at one state: τ_s = M ṡ' + c + g (Job 2018, eq. 3.49–3.52).

        Arguments as for :meth:`inverse_dynamics` (one state: position (3,), quaternion (4,),
        linear and angular velocity (3,), frame 0; ``data`` None = ``model.data``, not
        thread-safe). M (n, n) is the mass matrix of the free coordinates s (kg, kg·m, kg·m²),
        c (n,) the Coriolis/centrifugal and g (n,) the gravity wrench, rows as τ_s. The same
        validation and exceptions as inverse_dynamics (a non-finite term is a StateError).
        """
        data = self.data if data is None else data
        pos, quat = _array(position, 3, "position"), _array(quaternion_xyzw, 4, "quaternion_xyzw")
        if pos.ndim != 1 or quat.ndim != 1:
            raise StateError("dynamics_terms evaluates one state: position (3,) and quaternion (4,)")
        motion = [_array(linear_velocity, 3, "linear_velocity"), _array(angular_velocity, 3, "angular_velocity"),
                  np.zeros(3), np.zeros(3)]
        if any(m.ndim != 1 for m in motion):
            raise StateError("dynamics_terms evaluates one state: velocities of shape (3,)")
        rot = self._rotation(quat)
        self._check_dof(pos, rot, motion)
        q_legs = self._solve_legs(pos.tolist(), rot.tolist(), data)
        x = [float(v) for v in self._state_vector(rot, motion)]
        out = self._call_checked(self._module.dynamics_terms, x, q_legs)
        n = self.dof
        return out[:n * n].reshape(n, n), out[n * n:n * n + n], out[n * n + n:]

    def regressor(self, position, quaternion_xyzw, linear_velocity=(0, 0, 0), angular_velocity=(0, 0, 0),
                  linear_acceleration=(0, 0, 0), angular_acceleration=(0, 0, 0), base=False, data=None):
        """Parameter-linear form at one state: (Y, parameter names) with τ_s = Y p.

        Arguments as for :meth:`inverse_dynamics` (one state, frame 0; ``data`` None =
        ``model.data``, not thread-safe). ``base=False``: the DynPar 2 columns (links shared by all
        legs, then the platform) and p from :meth:`dynamics_parameters`; ``base=True`` (DynPar 3
        models): the base regressor Y_b and p_base (``model.base_parameters``). Y is (n, n_p).
        """
        data = self.data if data is None else data
        raw = (position, quaternion_xyzw, linear_velocity, angular_velocity, linear_acceleration, angular_acceleration)
        pos, quat, v, w, a, dw = [_floats(x, wd, n) for x, wd, n in zip(raw, _WIDTHS, _INPUT_NAMES)]
        rot = _quaternion_rotation(quat)
        self._check_dof_one(pos, rot, (v, w, a, dw))
        if base:
            if self.base_parameters is None:
                raise ArtifactError(f"{self.name}: the base regressor needs a model generated with --parameters 3")
            names = list(self.base_parameters)
            fn = self._module.base_regressor
        else:
            names = list(self.info["regressor_parameters"])
            fn = self._module.regressor
        q_legs = self._solve_legs(pos, rot, data)
        y = self._call_checked(fn, [*rot[0], *rot[1], *rot[2], *v, *w, *a, *dw], q_legs)
        return y.reshape(self.dof, len(names)), names

    def _call_checked(self, fn, x, q_legs):
        """A generated function at one state as a float array; a non-finite value is a StateError."""
        try:
            with np.errstate(all="ignore"):
                out = np.array(fn(math.sin, math.cos, math.sqrt, x, q_legs, self._params), dtype=float)
        except (OverflowError, ZeroDivisionError, ValueError):
            raise StateError(native.NON_FINITE) from None
        if not np.all(np.isfinite(out)):
            raise StateError(native.NON_FINITE)
        return out

    def dynamics_parameters(self):
        """DynPar 2 values of the regressor columns (links, then platform) for the current values."""
        vals = parameter_values(self.definition, self.values)
        return np.array([vals[n] for n in self.info["regressor_parameters"]])

    def leg_offset(self, i):
        return leg_offset(self.definition, i)

    def forward_dynamics(self, position, quaternion_xyzw, linear_velocity, angular_velocity, actuator_efforts,
                         external_wrench=None, data=None):
        """Platform accelerations under actuator efforts (and an external wrench): see forward.py."""
        from pkm_dynamics.runtime.forward import forward_dynamics

        return forward_dynamics(self, position, quaternion_xyzw, linear_velocity, angular_velocity,
                                actuator_efforts, external_wrench, data)
    def _state_vector(self, rot, motion):
        return [rot[..., i, j] for i in range(3) for j in range(3)] + [m[..., i] for m in motion for i in range(3)]


def _out_layout(n, n_legs, n_t):
    """name -> slice of the flat stream result (csource.py's pkm_evaluate ``out``)."""
    sizes = [("actuator_efforts", n), ("actuator_positions", n), ("actuator_velocities", n), ("platform_wrench", n),
             ("leg_joint_velocities", n_legs * n_t), ("leg_joint_accelerations", n_legs * n_t),
             ("inverse_jacobian", n * n), ("leg_joint_positions", n_legs * n_t)]
    layout, k = {}, 0
    for name, size in sizes:
        layout[name] = slice(k, k + size)
        k += size
    return layout


_WIDTHS = (3, 4, 3, 3, 3, 3)
_INPUT_NAMES = ("position", "quaternion_xyzw", "linear_velocity", "angular_velocity", "linear_acceleration",
                "angular_acceleration")


def _floats(x, width, name):
    try:
        vals = list(map(float, x))
    except (TypeError, ValueError, OverflowError):
        raise StateError(f"{name}: expected {width} numbers, got {_brief(x)}") from None
    if len(vals) != width:
        raise StateError(f"{name}: expected {width} numbers, got {len(vals)}")
    if not all(map(math.isfinite, vals)):
        raise StateError(f"{name}: contains NaN or inf ({vals})")
    return vals


def _state_floats(raw):
    """The 19 floats of one state (position, quaternion_xyzw, v, ω, a, ω̇), validated as _floats
    does each input: one pass for a good state, _floats' message (which input, what) otherwise."""
    try:
        if tuple(map(len, raw)) == _WIDTHS:
            vals = [*map(float, raw[0]), *map(float, raw[1]), *map(float, raw[2]), *map(float, raw[3]),
                    *map(float, raw[4]), *map(float, raw[5])]
            total = sum(vals)
            if total - total == 0.0:     # every value finite (inf/NaN make it NaN; an overflowing sum too)
                return vals
    except (TypeError, ValueError, OverflowError):
        pass
    return [v for x, wd, n in zip(raw, _WIDTHS, _INPUT_NAMES) for v in _floats(x, wd, n)]


def _quaternion_rotation(q):
    """Rows of R for a quaternion within QUATERNION_TOLERANCE of unit length (normalised)."""
    norm = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    if not abs(norm - 1.0) <= QUATERNION_TOLERANCE:
        raise StateError(f"quaternion is not a unit quaternion (norm {norm:.9g}, tolerance {QUATERNION_TOLERANCE})")
    return quaternion_rows(q[0] / norm, q[1] / norm, q[2] / norm, q[3] / norm)


def _state(a, k):
    return f"state {k}: " if np.ndim(a) == 2 else ""


def _array(x, width, name):
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise StateError(f"{name}: expected numbers, got {_brief(x)}") from None
    if a.shape[-1:] != (width,) or a.ndim not in (1, 2):
        raise StateError(f"{name}: expected shape ({width},) or (N, {width}), got {a.shape}")
    finite = np.isfinite(a).all(axis=-1)
    if not np.all(finite):
        k = int(np.argmin(np.atleast_1d(finite)))
        raise StateError(f"{_state(a, k)}{name}: contains NaN or inf")
    return a


def _brief(x):
    text = repr(x)
    return text if len(text) <= 80 else text[:77] + "..."
