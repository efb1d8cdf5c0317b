"""Runtime: load a precompiled model and evaluate inverse dynamics (no SymPy, no rclpy).

Like Pinocchio's Model/Data split, a :class:`Model` holds the immutable compiled functions and
one set of values; per-call state (the IK warm start) lives in a :class:`Data`, and the model
has a default one so ``model.inverse_dynamics(...)`` just works for a stream.
"""

import math
from dataclasses import dataclass

import numpy as np

from .errors import ArtifactError, DefinitionError, PkmDynamicsError, SingularityError, StateError
from . import native
from .ik import IK_TOLERANCE, MAX_ITERATIONS, MAX_STEP, PLANE_TOLERANCE, LegSolver
from .parameters import combine_payload, leg_offset, parameter_values, parameter_vector
from .rotations import matrix_to_quaternion, quaternion_to_matrix

QUATERNION_TOLERANCE = 1e-6   # |‖q‖ − 1| above this is an error, below it q is normalised
DOF_TOLERANCE = 1e-9          # allowed violation of the reduced-DOF rules (robot-definition.md)
MAX_CONDITION = 1e6           # κ₁ of a leg Jacobian or of J_s^qa above this is a singularity


@dataclass
class InverseDynamicsResult:
    actuator_efforts: np.ndarray       # (n,) or (N, n): N·m / N
    platform_wrench: np.ndarray        # (dof,) τ_s, free rows of [F; M about P] in frame 0
    leg_joint_positions: np.ndarray    # (n_legs, n_leg_joints) or (N, ...)
    leg_joint_velocities: np.ndarray
    leg_joint_accelerations: np.ndarray
    actuator_positions: np.ndarray
    actuator_velocities: np.ndarray
    actuator_accelerations: np.ndarray
    inverse_jacobian: np.ndarray       # J_s^qa (n, n): q̇_a = J ṡ


class Data:
    """Per-caller workspace: the last IK solution (warm start for streams)."""

    def __init__(self, home_solution):
        self.home = [list(q) for q in home_solution]
        self.q = [list(q) for q in home_solution]

    def reset(self):
        self.q = [list(q) for q in self.home]


def load_model(*args, **kwargs):
    """Compatibility alias of :func:`pkm_dynamics.loader.load_model` (the load-or-generate layer)."""
    from .loader import load_model as load

    return load(*args, **kwargs)


class Model:
    def __init__(self, definition, info, module, values, model_path, max_condition=MAX_CONDITION, backend="auto"):
        self.definition, self.info, self._module = definition, info, module
        self._overrides = {}
        self.values, self.model_path, self.max_condition = values, model_path, float(max_condition)
        if info.get("folded_values") and values.sha256() != info["values_sha256"]:
            raise ArtifactError(f"{model_path}: this model has its values folded in (--fold-values); other "
                                "values need the regular model (generate without --fold-values)")
        self.name, self.dof = definition.name, definition.dof
        self.platform_dof = tuple(definition.platform_dof)
        self.actuator_names = list(definition.actuator_names)
        self.actuator_types = list(info["actuator_types"])
        self.structure_sha256 = info["structure_sha256"]
        self.values_sha256 = values.sha256()
        self._params = parameter_vector(info["parameters"], parameter_values(definition, values))
        self._active = [leg.active_joint - 1 for leg in definition.legs]
        self._n_t = definition.n_leg_joints
        free = set(self.platform_dof)
        self._lin_free = [i for i, c in enumerate("xyz") if c in free]
        self._ang_free = [i for i, c in enumerate(("rx", "ry", "rz")) if c in free]
        self._solvers = [LegSolver(module.leg_ik, self._params, leg.base_rotation, leg.base_position,
                                   leg.coupling, self._lin_free, self._n_t, i, self.max_condition)
                         for i, leg in enumerate(values.legs)]
        self.home_position = np.array(values.home_position, dtype=float)
        self.home_quaternion = matrix_to_quaternion(values.home_rotation)
        self._check_home_rules()
        self.data = Data(self._home_ik())
        self._native = None
        self.base_parameters = None
        if info.get("parameter_form") == 3:     # DynPar 3: p_base from the generated regrouping function
            from .base_parameters import base_parameter_values

            base = base_parameter_values(module, definition, values, info)
            vals = parameter_values(definition, values)
            vals.update({n: 0.0 for n in info["base_parameters"]["dependent"]})
            vals.update(base)
            self._params = parameter_vector(info["parameters"], vals)
            for s in self._solvers:
                s.params = self._params
            self.base_parameters = base
        if backend not in ("auto", "c", "python"):
            raise ValueError(f"backend must be 'auto', 'c' or 'python', got {backend!r}")
        lib = native.load_library(model_path, info.get("c_library")) if backend != "python" else None
        if backend == "c" and lib is None:
            raise ArtifactError(f"{model_path}: no compiled C library "
                                f"({(info.get('c_library') or {}).get('reason', 'not built')})")
        if lib is not None:
            self._native = native.NativeEvaluator(
                lib, self._params, values.legs, (IK_TOLERANCE, PLANE_TOLERANCE, MAX_ITERATIONS, MAX_STEP,
                                                 self.max_condition),
                self.dof, len(values.legs), self._n_t)
        self.backend = "c" if self._native else "python"
        self._backend_choice = backend

    # ---- construction helpers -------------------------------------------------------------
    def _check_home_rules(self):
        r = self.values.home_rotation
        if not self._ang_free and not np.allclose(r, np.eye(3), atol=DOF_TOLERANCE):
            raise DefinitionError(["home.euler: the platform cannot rotate (platform_dof), so home must be "
                                   "without rotation"], self.definition.source)
        if self._ang_free == [2] and not abs(r[2, 2] - 1) < DOF_TOLERANCE:
            raise DefinitionError(["home.euler: only rotation about z is free, home rotates about x/y"],
                                  self.definition.source)

    def _home_ik(self):
        pos = [float(x) for x in self.home_position]
        rot = [[float(x) for x in row] for row in self.values.home_rotation]
        sol = []
        for i, (s, leg) in enumerate(zip(self._solvers, self.values.legs)):
            limit, s.max_condition = s.max_condition, math.inf   # home may be checked against any threshold
            try:
                q, _ = s.solve(s.target(pos, rot), [float(x) for x in leg.ik_seed])
            except PkmDynamicsError as exc:
                raise DefinitionError([f"legs[{i}].ik_seed: Newton from the seed does not reach home ({exc})"],
                                      self.definition.source) from None
            finally:
                s.max_condition = limit
            sol.append(q)
        return sol

    def with_values(self, constants=None, platform=None, links=None, gravity=None):
        """Same compiled model, other values (a dimensioning, masses, gravity): no regeneration.

        Overrides apply on top of this model's values (constants merge by name; platform, links,
        gravity replace what they name).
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
        model = Model(self.definition, self.info, self._module, values, self.model_path, self.max_condition,
                      self._backend_choice)
        model._overrides = merged
        return model

    def with_payload(self, mass, com=(0.0, 0.0, 0.0), inertia=(0.0,) * 6):
        """A payload rigidly attached to the platform (CoM in frame P, inertia about its CoM)."""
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
        return Data(self.data.home)

    # ---- evaluation -----------------------------------------------------------------------
    def inverse_dynamics(self, position, quaternion_xyzw, linear_velocity=(0, 0, 0), angular_velocity=(0, 0, 0),
                         linear_acceleration=(0, 0, 0), angular_acceleration=(0, 0, 0), data=None):
        """Actuator efforts of one state ((3,), (4,) inputs) or a batch ((N, 3), (N, 4))."""
        data = data or self.data
        raw = (position, quaternion_xyzw, linear_velocity, angular_velocity, linear_acceleration, angular_acceleration)
        if np.ndim(position) == 1:
            return self._evaluate_one(*[_floats(x, w, n) for x, w, n in zip(raw, _WIDTHS, _INPUT_NAMES)], data)
        arrays = [_array(x, w, n) for x, w, n in zip(raw, _WIDTHS, _INPUT_NAMES)]
        if any(a.ndim != 2 for a in arrays) or len({a.shape[0] for a in arrays}) != 1:
            raise StateError("inputs must all be single states ((3,), (4,)) or all batches of the same length N")
        rot = self._rotation(arrays[1])
        self._check_dof(arrays[0], rot, arrays[2:])
        return self._evaluate_batch(arrays[0], rot, arrays[2:], data)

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

    def _state_vector(self, rot, motion):
        return [rot[..., i, j] for i in range(3) for j in range(3)] + [m[..., i] for m in motion for i in range(3)]

    def _evaluate_one(self, pos, quat, v, w, a, dw, data):
        """One state in plain Python floats (the generated code is fastest on floats)."""
        rot = _quaternion_rotation(quat)
        motion = (v, w, a, dw)
        self._check_dof_one(pos, rot, motion)
        if self._native is not None:
            out, q_legs = self._native.evaluate(rot[0] + rot[1] + rot[2] + v + w + a + dw, pos, data.q)
            data.q = q_legs
            return self._native_single(out, v, w)
        f = self._module
        q_legs = [s.solve(s.target(pos, rot), q0)[0] for s, q0 in zip(self._solvers, data.q)]
        x = rot[0] + rot[1] + rot[2] + v + w + a + dw
        out = f.platform_wrench(math.sin, math.cos, math.sqrt, x, q_legs, self._params)
        jinv = np.array(f.inverse_jacobian(math.sin, math.cos, math.sqrt, x, q_legs, self._params)).reshape(self.dof,
                                                                                                            self.dof)
        efforts = self._solve_efforts(jinv, np.array(out[:self.dof]))
        data.q = q_legs
        return self._result(out, q_legs, jinv, efforts, [np.array(m) for m in motion], batch=False)

    def _check_dof_one(self, pos, rot, motion):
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

    def _result(self, out, q_legs, jinv, efforts, motion, batch):
        n, nt, nl = self.dof, self._n_t, len(self._solvers)
        tail = np.array(out, dtype=float)
        if batch:
            tail = tail.T                                   # (N, outputs)
        tau_s = tail[..., :n]
        qd = tail[..., n:n + nl * nt].reshape(tail.shape[:-1] + (nl, nt))
        qdd = tail[..., n + nl * nt:].reshape(tail.shape[:-1] + (nl, nt))
        q = np.array(q_legs, dtype=float)
        if batch:
            q = np.moveaxis(q, -1, 0)                       # (N, legs, joints)
        idx = np.arange(nl)
        twist = np.concatenate([motion[0][..., self._lin_free], motion[1][..., self._ang_free]], axis=-1)
        return InverseDynamicsResult(
            actuator_efforts=efforts, platform_wrench=tau_s, leg_joint_positions=q,
            leg_joint_velocities=qd, leg_joint_accelerations=qdd,
            actuator_positions=q[..., idx, self._active],
            actuator_velocities=np.matmul(jinv, twist[..., None])[..., 0],
            actuator_accelerations=qdd[..., idx, self._active], inverse_jacobian=jinv)

    def _native_single(self, out, v, w):
        n, nt, nl = self.dof, self._n_t, len(self._solvers)
        k = 2 * n + 2 * nl * nt
        jinv = out[k:k + n * n].reshape(n, n)
        q = out[k + n * n:].reshape(nl, nt)
        qd = out[2 * n:2 * n + nl * nt].reshape(nl, nt)
        qdd = out[2 * n + nl * nt:k].reshape(nl, nt)
        idx = np.arange(nl)
        twist = np.array([v[i] for i in self._lin_free] + [w[i] for i in self._ang_free])
        return InverseDynamicsResult(
            actuator_efforts=out[:n], platform_wrench=out[n:2 * n], leg_joint_positions=q,
            leg_joint_velocities=qd, leg_joint_accelerations=qdd, actuator_positions=q[idx, self._active],
            actuator_velocities=jinv @ twist, actuator_accelerations=qdd[idx, self._active], inverse_jacobian=jinv)

    def _native_result(self, out, motion):
        """Results of the C evaluator's rows (N, NOUT) as N single-state results."""
        n, nt, nl = self.dof, self._n_t, len(self._solvers)
        k = 2 * n + 2 * nl * nt
        jinv = out[:, k:k + n * n].reshape(-1, n, n)
        q = out[:, k + n * n:].reshape(-1, nl, nt)
        return self._result(out[:, n:k].T, q.transpose(1, 2, 0), jinv, out[:, :n], motion, batch=True)

    def _evaluate_batch(self, pos, rot, motion, data):
        if self._native is not None:
            x = np.concatenate([rot.reshape(-1, 9)] + list(motion), axis=1)
            out, q_last = self._native.evaluate_batch(x, pos, data.q)
            data.q = q_last
            return self._native_result(out, motion)
        f = self._module
        n_states = pos.shape[0]
        q_legs = []
        for s, q0 in zip(self._solvers, data.q):
            target = s.target([pos[:, i] for i in range(3)], [[rot[:, i, j] for j in range(3)] for i in range(3)])
            start = [np.full(n_states, v) for v in q0]
            q, _ = s.solve_batch(target, start)
            q_legs.append(q)
        x = self._state_vector(rot, motion)
        out = f.platform_wrench(np.sin, np.cos, np.sqrt, x, q_legs, self._params)
        jv = f.inverse_jacobian(np.sin, np.cos, np.sqrt, x, q_legs, self._params)
        jinv = np.moveaxis(np.array(np.broadcast_arrays(*[np.broadcast_to(np.asarray(v, float), (n_states,))
                                                          for v in jv])), 0, -1).reshape(n_states, self.dof, self.dof)
        tau = np.moveaxis(np.array(np.broadcast_arrays(*[np.broadcast_to(np.asarray(v, float), (n_states,))
                                                         for v in out[:self.dof]])), 0, -1)
        efforts = self._solve_efforts(jinv, tau)
        q_arr = [np.array(np.broadcast_arrays(*q)) for q in q_legs]   # (legs)(joints, N)
        out = [np.broadcast_to(np.asarray(v, float), (n_states,)) for v in out]
        return self._result(out, q_arr, jinv, efforts, motion, batch=True)

    def dynamics_terms(self, position, quaternion_xyzw, linear_velocity=(0, 0, 0), angular_velocity=(0, 0, 0)):
        """(M, c, g) in quasi-coordinates at one state: τ_s = M s̈ + c + g (seed eq. 3.49–3.52)."""
        pos, quat = _array(position, 3, "position"), _array(quaternion_xyzw, 4, "quaternion_xyzw")
        if pos.ndim != 1 or quat.ndim != 1:
            raise StateError("dynamics_terms evaluates one state: position (3,) and quaternion (4,)")
        motion = [_array(linear_velocity, 3, "linear_velocity"), _array(angular_velocity, 3, "angular_velocity"),
                  np.zeros(3), np.zeros(3)]
        rot = self._rotation(quat)
        self._check_dof(pos, rot, motion)
        q_legs = [s.solve(s.target(pos.tolist(), rot.tolist()), q0)[0] for s, q0 in zip(self._solvers, self.data.q)]
        self.data.q = q_legs
        x = [float(v) for v in self._state_vector(rot, motion)]
        out = np.array(self._module.dynamics_terms(math.sin, math.cos, math.sqrt, x, q_legs, self._params), float)
        n = self.dof
        return out[:n * n].reshape(n, n), out[n * n:n * n + n], out[n * n + n:]

    def regressor(self, position, quaternion_xyzw, linear_velocity=(0, 0, 0), angular_velocity=(0, 0, 0),
                  linear_acceleration=(0, 0, 0), angular_acceleration=(0, 0, 0), base=False):
        """Parameter-linear form at one state: (Y, parameter names) with τ_s = Y p.

        ``base=False``: the DynPar 2 columns (links shared by all legs, then the platform) and p from
        :meth:`dynamics_parameters`; ``base=True`` (DynPar 3 models): the base regressor Y_b and
        p_base (``model.base_parameters``).
        """
        raw = (position, quaternion_xyzw, linear_velocity, angular_velocity, linear_acceleration, angular_acceleration)
        pos, quat, v, w, a, dw = [_floats(x, wd, n) for x, wd, n in zip(raw, _WIDTHS, _INPUT_NAMES)]
        rot = _quaternion_rotation(quat)
        self._check_dof_one(pos, rot, (v, w, a, dw))
        q_legs = [s.solve(s.target(pos, rot), q0)[0] for s, q0 in zip(self._solvers, self.data.q)]
        x = rot[0] + rot[1] + rot[2] + v + w + a + dw
        if base:
            if self.base_parameters is None:
                raise ArtifactError(f"{self.name}: the base regressor needs a model generated with --parameters 3")
            names = list(self.base_parameters)
            fn = self._module.base_regressor
        else:
            names = list(self.info["regressor_parameters"])
            fn = self._module.regressor
        y = np.array(fn(math.sin, math.cos, math.sqrt, x, q_legs, self._params), dtype=float)
        return y.reshape(self.dof, len(names)), names

    def dynamics_parameters(self):
        """DynPar 2 values of the regressor columns (links, then platform) for the current values."""
        vals = parameter_values(self.definition, self.values)
        return np.array([vals[n] for n in self.info["regressor_parameters"]])

    def leg_offset(self, i):
        return leg_offset(self.definition, i)


_WIDTHS = (3, 4, 3, 3, 3, 3)
_INPUT_NAMES = ("position", "quaternion_xyzw", "linear_velocity", "angular_velocity", "linear_acceleration",
                "angular_acceleration")


def _floats(x, width, name):
    try:
        vals = [float(v) for v in x]
    except (TypeError, ValueError):
        raise StateError(f"{name}: expected {width} numbers, got {x!r}") from None
    if len(vals) != width:
        raise StateError(f"{name}: expected {width} numbers, got {len(vals)}")
    if not all(math.isfinite(v) for v in vals):
        raise StateError(f"{name}: contains NaN or inf ({vals})")
    return vals


def _quaternion_rotation(q):
    norm = math.sqrt(sum(c * c for c in q))
    if not abs(norm - 1.0) <= QUATERNION_TOLERANCE:
        raise StateError(f"quaternion is not a unit quaternion (norm {norm:.9g}, tolerance {QUATERNION_TOLERANCE})")
    x, y, z, w = (c / norm for c in q)
    return [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]


def _state(a, k):
    return f"state {k}: " if np.ndim(a) == 2 else ""


def _array(x, width, name):
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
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
