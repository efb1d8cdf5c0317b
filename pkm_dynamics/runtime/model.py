"""Runtime Model: a compiled PKM model with one set of values, loaded from its artifact.

Model/Data split as in Pinocchio:

- a :class:`Model` holds the compiled functions, one set of values, the assembly mode fixed at
  home and the (immutable) C evaluator handle. It is immutable all the way down: its attributes
  cannot be set or deleted, and what they hold are tuples, read-only arrays (``flags.writeable``
  False) and read-only mappings (``types.MappingProxyType``, nested too). It holds no workspace,
  so any number of threads may share it. :meth:`Model.with_values` and :meth:`Model.with_payload`
  return new models.
- a :class:`~pkm_dynamics.runtime.data.Data` (``model.create_data()``) holds everything a call
  writes: the IK warm start and every scratch buffer, including the C evaluator's buffers.

The algorithms are free functions, one module each, taking the model first; the Model's methods
are those functions (``model.inverse_dynamics(...)`` is ``inverse_dynamics(model, ...)``):
inverse_dynamics.py (τ_a of one state, a batch, the stream call), dynamics_terms.py (M, c, g),
regressor.py (τ_s = Y p), forward.py (platform accelerations from τ_a), simulate.py.

The calls without ``data`` (``data=None``) use the calling thread's own default Data of the
model (``model.data``, :func:`~pkm_dynamics.runtime.data.default_data`, kept outside the
Model): convenient and safe in any number of threads, each thread getting exactly the results
it would get alone. Pass your own Data to control the warm start (one per stream).

Conventions (docs/robot-definition.md): SI units; frame 0 = robot base; the pose is the position
of the platform origin P in frame 0 and the orientation of P in frame 0 as a unit quaternion
(x, y, z, w); the twist is [v; ω], the linear velocity of P and the angular velocity, both in
frame 0 (never Euler rates); the acceleration is [dv/dt; dω/dt] in frame 0. With s the free
coordinates (``platform_dof``) the model evaluates (Job 2018, Studienarbeit, Leibniz Universität
Hannover, eq. 3.48–3.54)

    τ_s = M(x) ṡ' + c(x, ṡ) + g(x)             platform wrench [F; M about P] in frame 0, free rows
    q̇_a = J_s^qa ṡ,   τ_a = J_s^qa⁻ᵀ τ_s        actuator velocities and efforts
"""

import dataclasses
import functools
import math
import numbers
import warnings

import numpy as np

from pkm_dynamics.artifact import c_kernel
from pkm_dynamics.artifact.base_parameters import base_parameter_values
from pkm_dynamics.core.checks import dependent_torsion, DOF_TOLERANCE, free_axes, QUATERNION_TOLERANCE
from pkm_dynamics.core.errors import ArtifactError, DefinitionError, PkmDynamicsError, StateError
from pkm_dynamics.core.frozen import freeze, read_only, thaw
from pkm_dynamics.core.rotations import matrix_to_quaternion
from pkm_dynamics.definition.parameters import (combine_payload, leg_offset, parameter_values,
                                                parameter_vector)
from pkm_dynamics.kinematics.full_frame import full_frame_solvers
from pkm_dynamics.kinematics.ik import (IK_TOLERANCE, leg_ik_function, LegSolver, MAX_ITERATIONS, MAX_STEP,
                                        PLANE_TOLERANCE)
from pkm_dynamics.kinematics.tool_axis import close_loop
from pkm_dynamics.runtime import dynamics_terms as terms
from pkm_dynamics.runtime import file_values, forward, native
from pkm_dynamics.runtime import forward_kinematics as fk
from pkm_dynamics.runtime import inverse_dynamics as inverse
from pkm_dynamics.runtime import regressor as linear
from pkm_dynamics.runtime.data import Data, default_data
from pkm_dynamics.runtime.friction import friction_coefficients, friction_regressor
from pkm_dynamics.runtime.inverse_dynamics import InverseDynamicsResult, PreparedBatch
from pkm_dynamics.runtime.state import brief

__all__ = ["Model", "Data", "InverseDynamicsResult", "PreparedBatch", "QUATERNION_TOLERANCE",
           "DOF_TOLERANCE", "MAX_CONDITION", "default_data"]

MAX_CONDITION = 1e6           # κ₁ of a leg Jacobian or of J_s^qa above this is a singularity


class Model:
    """A compiled PKM model with one set of values; immutable and shareable across threads.

    Attributes (all read-only): ``name``, ``dof`` (n), ``platform_dof`` (tuple),
    ``actuator_names`` and ``actuator_types`` (tuples, n_actuators entries), ``n_actuators`` (n_a),
    ``redundant`` (n_a > n: actuation redundancy), ``actuator_weights`` (n_a,) (W of the weighted
    minimum-norm efforts), ``home_position`` (3,) and
    ``home_quaternion`` (4,) (read-only arrays), ``definition`` and ``values`` (frozen, with
    read-only mappings, tuples and arrays), ``info`` (model.json as a read-only mapping),
    ``structure_sha256``, ``values_sha256``, ``model_path``, ``max_condition``, ``backend``
    ('c' or 'python'), ``backend_reason`` (None for 'c', else why the NumPy fallback runs),
    ``out_size`` and ``out_layout`` (the flat stream result), ``base_parameters`` (DynPar 3
    models: name -> p_base, else None), ``friction`` ((n, 3) coulomb, viscous, offset per
    actuator, or None: runtime/friction.py), ``values_file`` (the ValuesFile whose dynamics
    parameters and friction the model uses, or None). It holds no workspace: ``create_data()`` gives one, and
    ``data=None`` uses the calling thread's own default Data (``model.data``, a read-only property
    over :func:`~pkm_dynamics.runtime.data.default_data`).
    """

    def __init__(self, definition, info, module, values, model_path, max_condition=MAX_CONDITION, backend="auto",
                 _overrides=None, _library=None, _values_file=None):
        definition, values = frozen_definition(definition), frozen_values(values)
        # _values_file: (ValuesFile, the DynPar 2 vector it was applied at) or None (file_values.py)
        self.definition, self.info, self._module = definition, freeze(info), module
        self._overrides = freeze(_overrides or {})
        self.values, self.model_path, self.max_condition = values, model_path, _checked_max_condition(max_condition)
        if info.get("folded_values") and values.sha256() != info["values_sha256"]:
            raise ArtifactError(f"{model_path}: this model has its values folded in (--fold-values); other "
                                "values need the regular model (generate without --fold-values)")
        self.name, self.dof = definition.name, definition.dof
        self.platform_dof = tuple(definition.platform_dof)
        self.actuator_names = tuple(definition.actuator_names)
        self.actuator_types = tuple(info["actuator_types"])
        self.structure_sha256 = info["structure_sha256"]
        self._values_file = _values_file
        self.values_file = _values_file[0] if _values_file else None
        self.n_actuators, self.redundant = definition.n_actuators, definition.redundant
        self.actuator_weights = read_only(np.array(definition.actuator_weights, dtype=float))
        self.friction = friction_coefficients(definition, values,
                                              self.values_file.friction if self.values_file else None)
        self._params = parameter_vector(info["parameters"], self._file_parameters(parameter_values(definition, values),
                                                                                  2, module, values, info))
        self._actuator_legs = tuple(i for i, _ in definition.actuators)
        self._active = tuple(j for _, j in definition.actuators)         # per actuator: its joint (0-based)
        self._n_t = definition.n_leg_joints
        self._active_index = read_only(np.array([i * self._n_t + a for i, a in definition.actuators]))  # q_a in q
        self._dependent = dependent_torsion(self.platform_dof)     # 3T2R (runtime/dependent_torsion.py)
        self.out_layout = freeze(inverse.out_layout(self.dof, len(definition.legs), self._n_t, self.n_actuators,
                                                    self._dependent))
        self.out_size = max(s.stop for s in self.out_layout.values())
        lin_free, ang_free = free_axes(self.platform_dof)
        self._lin_free, self._ang_free = tuple(lin_free), tuple(ang_free)
        self._free = (self._lin_free, self._ang_free)
        self._all_free = len(self.platform_dof) == 6        # 3T3R: no DOF rule to check
        self._twist_index = read_only(np.array([9 + i for i in lin_free] + [12 + i for i in ang_free]))   # ṡ in x
        self.home_position = read_only(np.array(values.home_position, dtype=float))
        self.home_quaternion = read_only(matrix_to_quaternion(values.home_rotation))
        self._check_home_rules()
        self._build(module, values, info, backend, _library)
        self._backend_choice = backend
        self._frozen = True

    def _build(self, module, values, info, backend, library):
        """The leg solvers with the home assembly mode, the base parameters and the C evaluator."""
        full_frame = self.definition.full_frame
        if full_frame:       # all chain joints for the last frame (kinematics/full_frame.py)
            solvers = full_frame_solvers(self.definition, values, self.max_condition)
        else:
            solvers = [LegSolver(leg_ik_function(module, self.definition, i), self._params, leg.base_rotation,
                                 leg.base_position, leg.coupling, list(self._lin_free), self._n_t, i,
                                 self.max_condition, values.leg_chain(i)[:self._n_t],
                                 list(values.leg_limits(i) or ())[:self._n_t] or None)
                       for i, leg in enumerate(values.legs)]
        self._solvers = tuple(solvers)
        # its home is written by _solve_home
        weights = [float(w) for w in self.actuator_weights] if self.redundant else []     # G_WEIGHTS, last
        geometry = (native.asymmetric_frame_geometry_vector(self._solvers, self._n_t)
                    if full_frame and self.definition.asymmetric else       # redundancy there is refused
                    native.frame_geometry_vector(self._solvers, self._n_t) + weights if full_frame else
                    native.asymmetric_geometry_vector(self._solvers, self._n_t) + weights
                    if self.definition.asymmetric else native.geometry_vector(self._solvers, self._n_t, weights))
        lib, self.backend_reason = self._library(backend, len(geometry), library)
        home, solvers, geometry = self._solve_home(lib, geometry)
        self._home_solution = tuple(tuple(q) for q in home)
        self._solvers = tuple(solvers)
        self._native = None       # the DynPar 3 fit below evaluates on the NumPy module
        base = None
        if info.get("parameter_form") == 3:     # DynPar 3: p_base from the generated regrouping function
            base = (file_values.applied_parameters(self.definition, info, module, values, *self._values_file)
                    if self._values_file else base_parameter_values(module, self.definition, values, info))
            vals = parameter_values(self.definition, values)
            vals.update({n: 0.0 for n in info["base_parameters"]["dependent"]})
            vals.update(base)
            self._params = parameter_vector(info["parameters"], vals)
            for s in self._solvers:
                s.params = self._params
        self.base_parameters = freeze(base) if base is not None else None
        if lib is not None:
            self._native = native.NativeEvaluator(lib, self._params, geometry, self._options(), self.dof,
                                                  len(self._solvers), self._n_t, self._solvers,
                                                  self.definition.n_chain_joints, self.n_actuators,
                                                  self.closed_home_rotation if self._dependent else None)
        self.backend = "c" if self._native else "python"

    def _file_parameters(self, vals, form, module, values, info):
        """``vals`` (name -> value) with a DynPar ``form`` values file's parameters on top (else as is)."""
        if self._values_file and self._values_file[0].parameter_form == form:
            vals.update(file_values.applied_parameters(self.definition, info, module, values, *self._values_file))
        return vals

    @functools.cached_property
    def values_sha256(self):
        """sha256 of the values (Values.sha256), computed on first use: a design of a sweep never needs it."""
        return self.values.sha256()

    @property
    def data(self):
        """The calling thread's default Data of this model, what ``data=None`` uses (kept outside the
        Model by :func:`~pkm_dynamics.runtime.data.default_data`; another thread sees its own)."""
        return default_data(self)

    def __setattr__(self, name, value):
        if self.__dict__.get("_frozen"):
            raise AttributeError(f"a Model is immutable (tried to set {name!r}); use with_values/with_payload "
                                 "for other values and a Data (create_data) for per-call state")
        object.__setattr__(self, name, value)

    def __delattr__(self, name):
        raise AttributeError(f"a Model is immutable (tried to delete {name!r})")

    # ---- construction helpers -------------------------------------------------------------
    def _library(self, backend, g_size, library=None):
        """(C library or None, reason for the NumPy fallback or None); never silent. ``library``: the C
        library another model of this artifact loaded (with_values), instead of looking it up (the
        layout check runs either way)."""
        if backend not in ("auto", "c", "python"):
            raise ValueError(f"backend must be 'auto', 'c' or 'python', got {backend!r}")
        if backend == "python":
            return None, "backend='python' requested"
        c_library = thaw(self.info.get("c_library"))        # a plain dict: the loader checks its types
        lib, reason = (library, None) if library is not None else native.load_library(self.model_path, c_library)
        reason = reason or native.layout_mismatch(lib, self.out_size, g_size)
        if reason:
            if backend == "c":
                raise ArtifactError(f"{self.model_path}: backend='c' is not available: {reason}")
            warnings.warn(f"pkm_dynamics model {self.name}: using the NumPy fallback backend ({reason})",
                          native.FallbackWarning, stacklevel=5)   # the caller of Model(...)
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
        if self._ang_free == (2,) and not abs(r[2, 2] - 1) < DOF_TOLERANCE:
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
        if self._dependent:       # 3T2R: home gives the tool axis; the legs fix the rotation about it
            rot = self._closed_home(pos, rot, seeds)
        if lib is None:
            sol = self._home_ik(pos, rot, seeds)
            return sol, [s.with_home(q) for s, q in zip(self._solvers, sol)], None
        branch_at = None
        if self.definition.full_frame:      # the full start (coupling rows fitted at the seed), as _home_ik
            seeds = [self._frame_start(i, s, pos, rot, seed) for i, (s, seed) in enumerate(zip(self._solvers, seeds))]
            branch_at = (c_kernel.asymmetric_frame_branch_offsets if self.definition.asymmetric else
                         c_kernel.frame_branch_offset)(len(seeds), len(seeds[0]), self._n_t)
        elif self.definition.asymmetric:    # G_BRANCH + i of leg i's view
            branch_at = c_kernel.asymmetric_branch_offsets(len(seeds), self._n_t)
        status, info, g, sol, branch = native.solve_home(lib, self._params, geometry, self._options(), rot, pos, seeds,
                                                         branch_at)
        if status:
            try:
                native.raise_status(status, info, self._solvers)
            except PkmDynamicsError as exc:
                raise self._home_error(max(int(info[0]), 0), exc) from None
        return sol, [s.with_home(q, b) for s, q, b in zip(self._solvers, sol, branch)], g

    def _frame_start(self, i, solver, pos, rot, seed):
        """The full start of full-frame leg ``i`` from its ``ik_seed`` (FullFrameLegSolver.start)."""
        try:
            return solver.start(solver.target(pos, rot), seed)
        except PkmDynamicsError as exc:
            raise self._home_error(i, exc) from None

    def _home_ik(self, pos, rot, seeds):
        """The Python home IK (see _solve_home): every leg, then the limits (the C kernel's order)."""
        sol = []
        for i, (s, seed) in enumerate(zip(self._solvers, seeds)):
            limit, s.max_condition = s.max_condition, math.inf   # home may be checked against any threshold
            try:
                target = s.target(pos, rot)
                sol.append(s.solve(target, s.start(target, seed))[0])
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

    def _closed_home(self, pos, rot, seeds):
        """3T2R: the home orientation with the dependent rotation about its tool axis (the legs' loop
        closure from the ik_seeds); also the model's home_quaternion."""
        starts = []
        for i, (s, seed) in enumerate(zip(self._solvers, seeds)):
            try:
                starts.append(s.start(s.target(pos, rot), seed))
            except PkmDynamicsError as exc:
                raise self._home_error(i, exc) from None
        try:
            _, closed, _ = close_loop(self._solvers, pos, rot, 0.0, starts)
        except PkmDynamicsError as exc:
            raise DefinitionError([f"home: the legs' loop closure from the ik_seeds does not reach home ({exc})"],
                                  self.definition.source) from None
        self.closed_home_rotation = read_only(np.array(closed))
        self.home_quaternion = read_only(matrix_to_quaternion(closed))
        return [[float(x) for x in row] for row in closed]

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
        if self._values_file:
            file_values.check_overrides(self.values_file, constants, links)
        merged = thaw(self._overrides)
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
                     self._backend_choice, _overrides=merged, _library=self._native.lib if self._native else None,
                     _values_file=self._values_file)

    def with_values_file(self, values_file):
        """A new Model, the same compiled code, whose dynamics parameters and friction come from
        ``values_file`` (a path or a ValuesFile, artifact/values_file.py): a DynPar 2 file on a DynPar
        2 model, a DynPar 3 file on a DynPar 3 model (``load_model(..., values=path)`` picks the
        artifact). The file's numbers hold at this model's values; a later payload or gravity adds
        what it changes, other constants or links are refused (runtime/file_values.py). Raises
        ValuesFileError (one line naming the file and the key); this model is unchanged."""
        vf = file_values.checked_values_file(values_file, self.definition, self.info)
        reference = file_values.reference_parameters(self.definition, self.info, self.values)
        return Model(self.definition, self.info, self._module, self.values, self.model_path, self.max_condition,
                     self._backend_choice, _overrides=thaw(self._overrides),
                     _library=self._native.lib if self._native else None, _values_file=(vf, reference))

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
                             f"got com {brief(com)}, inertia {brief(inertia)}")
        if mass == 0:
            return self.with_values()
        return self.with_values(platform=combine_payload(self.values.platform, float(mass), com, inertia))

    def create_data(self):
        """A new :class:`Data` (warm start at the home solution, own buffers) for one thread/stream."""
        return Data(self)

    # ---- the algorithms: the free functions themselves, bound as methods (model first, as Pinocchio's
    # algorithms take the model first; no wrapper frame on the stream's hot path) -----------------------
    inverse_dynamics = inverse.inverse_dynamics
    inverse_dynamics_into = inverse.inverse_dynamics_into
    prepare_batch = inverse.prepare_batch
    inverse_dynamics_prepared = inverse.inverse_dynamics_prepared
    dynamics_terms = terms.dynamics_terms
    regressor = linear.regressor
    dynamics_parameters = linear.dynamics_parameters
    forward_dynamics = forward.forward_dynamics
    forward_kinematics = fk.forward_kinematics
    friction_regressor = friction_regressor
    platform_motion = fk.platform_motion

    def leg_offset(self, i):
        return leg_offset(self.definition, i)


def frozen_values(values):
    """``values`` with read-only containers all the way down (mappings, tuples, read-only arrays)."""
    if getattr(values, "_pkm_frozen", False):
        return values

    def frozen_bodies(links):
        return tuple(dataclasses.replace(b, com=read_only(np.asarray(b.com, float)),
                                         inertia=read_only(np.asarray(b.inertia, float))) for b in links)

    bodies = frozen_bodies(values.links)
    own = [{"chain": None if leg.chain is None else freeze(leg.chain),
            "links": None if leg.links is None else frozen_bodies(leg.links),
            "limits": None if leg.limits is None else freeze(leg.limits),
            "rate_limits": None if leg.rate_limits is None else freeze(leg.rate_limits)}
           for leg in values.legs]       # a leg's own chain and links (asymmetric PKMs)
    legs = tuple(dataclasses.replace(leg, **own[i], **{f: read_only(np.asarray(getattr(leg, f), float))
                                                       for f in ("base_position", "base_rotation", "coupling",
                                                                 "ik_seed")})
                 for i, leg in enumerate(values.legs))
    platform = dataclasses.replace(values.platform, com=read_only(np.asarray(values.platform.com, float)),
                                   inertia=read_only(np.asarray(values.platform.inertia, float)))
    out = dataclasses.replace(values, constants=freeze(values.constants), chain=freeze(values.chain), links=bodies,
                              platform=platform, legs=legs, gravity=read_only(np.asarray(values.gravity, float)),
                              home_position=read_only(np.asarray(values.home_position, float)),
                              home_rotation=read_only(np.asarray(values.home_rotation, float)),
                              limits=freeze(values.limits), rate_limits=freeze(values.rate_limits))
    object.__setattr__(out, "_pkm_frozen", True)
    return out


def frozen_definition(definition):
    """``definition`` with read-only mappings for its constants and the joints' MDH entries."""
    if getattr(definition, "_pkm_frozen", False):
        return definition

    def frozen_chain(rows):
        return tuple(dataclasses.replace(j, mdh=freeze(j.mdh)) for j in rows)

    legs = tuple(leg if leg.chain is None else dataclasses.replace(leg, chain=frozen_chain(leg.chain))
                 for leg in definition.legs)
    out = dataclasses.replace(definition, constants=freeze(definition.constants), chain=frozen_chain(definition.chain),
                              links=tuple(definition.links), legs=legs)
    object.__setattr__(out, "_pkm_frozen", True)
    return out


def _checked_max_condition(x):
    """``max_condition`` as a float: finite and >= 1 (κ₁ >= 1 for every matrix, so a smaller bound
    refuses every state, and NaN or inf would let a singular Jacobian through)."""
    value = float(x) if isinstance(x, numbers.Real) and not isinstance(x, bool) else math.nan
    if not (math.isfinite(value) and value >= 1.0):
        raise StateError(f"max_condition: expected a finite number >= 1 (a bound on the condition number "
                         f"kappa_1), got {brief(x)}")
    return value
