"""The two reference projections of Job 2018 (§3.1, §3.2) as independent generators, and a driver.

- ``constraint`` (ParaDyn style, :mod:`.method_constraint`): minimal coordinates z = (r_P, Euler
  angles), J_z^{qj} = −B⁻¹A from the implicit constraints h(z, q_j) = 0, Euler-angle rates as
  velocities, τ_z = τ_P,z + Σ J_z^{qjᵀ} τ_j and τ_a = (J_z^{qa})⁻ᵀ τ_z.
- ``newton_euler`` (OpenSYMORO style, :mod:`.method_newton_euler`): recursive Newton–Euler on
  the tree cut at the coupling joints, τ_a = τ_a,tree + J_qa^{qp ᵀ} τ_p (eq. 3.9), the platform's
  virtual-joint forces (its wrench) among the passive τ_p.

Both handle full-frame legs (``coupling_euler``), each in its own way (see its module): the
six-row closure of the last frame in the constraint method, the 6-D coupling wrench through the
cut frame in the Newton–Euler method. Their 6 × n leg matrices are not square, so the generated
``leg_frames`` returns them and :func:`frame_inverses` computes the left inverses at run time.

Both handle asymmetric PKMs (a leg's own ``chain``, ``coupling_joint``, ``links``): every leg
carries its own MDH rows and link bodies (:class:`LegSymbols`), and legs of one structure
(``RobotDefinition.leg_structure_groups``) share what a method derives on a generic leg (the
constraint method's Lagrange leg model, both methods' simplified Jacobian inverse), each leg
substituting its joints and its own chain and link symbols (``LegSymbols.own``); with full-frame
legs each structure's whole chain (``LegStructure.frame_rows``, ``LegSymbols.frame_rows``). A
passive leg (``active_joint: []``, ``LegSymbols.active`` None) has no row of J and no tree effort.

Both handle 3T2R platforms (the rotation about the tool axis fixed by the legs, full-frame legs):
each is generated on the whole twist (``Setup.dependent``: six platform coordinates, the sixth the
rotation about the tool axis) with a ``closure_terms`` function of its legs' closure rows, and
:mod:`.dependent` eliminates the sixth coordinate at run time in the method's own coordinates
(the constraint method's φ3, the Newton–Euler method's ω·z) and reduces the six rows to the five
free ones, as the main model does with its own (runtime/dependent_torsion.py).

:func:`generate_method` returns the generated Python source (straight-line, CSE'd, emitted with
:func:`codegen.emit_function`) and its operation counts (:func:`codegen.count_operations`, the
same counter as the main model). :func:`evaluate_method` loads that source as a module from a
file in a temporary folder and evaluates the actuator efforts at one state, given the leg joint
positions (from the main model's IK). Neither is part of the runtime model; they are
cross-checks and the comparison columns of the operation-count report.
"""

import importlib.util
import math
from pathlib import Path
import tempfile
import time

import numpy as np
import sympy as sp

from pkm_dynamics.artifact.format import regressor_names
from pkm_dynamics.core.checks import dependent_torsion, TWIST_AXES
from pkm_dynamics.core.errors import ArtifactError
from pkm_dynamics.core.rotations import axis_rotation, EULER_CONVENTIONS, quaternion_to_matrix
from pkm_dynamics.definition.parameters import (body_names, leg_link_suffixes, leg_names, own_leg_names,
                                                parameter_names, parameter_values, parameter_vector)
from pkm_dynamics.generator.codegen import count_operations, emit_function
from pkm_dynamics.generator.leg_structures import leg_rows, leg_symbol, own_generic_symbols
from pkm_dynamics.generator.methods import (constraint as method_constraint, dependent as method_dependent,
                                            newton_euler as method_newton_euler)
from pkm_dynamics.generator.parameter_forms import dynpar1_substitution
from pkm_dynamics.generator.sympy_expressions import expression_to_sympy

METHODS = ("constraint", "newton_euler")
SIGNATURE = "sin, cos, sqrt, X, Q, P"
FRAME_SIGNATURE = "sin, cos, sqrt, X, Q, P, K"   # full-frame legs: K holds each leg's n × 6 left inverse
FRAME_ROWS = 6
_DUMMY_C = "static void unused(void)"   # emit_function also writes C; these generators use the Python part


class Setup:
    """Symbols shared by both generators: parameters (same vector as the main model), MDH rows, legs."""

    def __init__(self, definition):
        self.definition = definition
        self.names = parameter_names(definition)
        self.sym = {n: sp.Symbol(n) for n in self.names}
        self.loads = {s: f"P[{i}]" for i, s in enumerate(self.sym.values())}
        self.n_t = definition.n_leg_joints
        self.full_frame = definition.full_frame
        self.n_q = definition.n_chain_joints          # joints per leg in Q (all chain rows for full-frame legs)
        self.chain_rows = []
        for i, j in enumerate(definition.chain):
            row = {"type": j.type}
            for k, e in j.mdh.items():
                row[k] = self.sym[f"c{i + 1}_{k}"] if not e.is_literal else expression_to_sympy(e, {})
            self.chain_rows.append(row)
        self.rows = self.chain_rows[:definition.coupling_joint]
        # 3T2R: both methods are generated on the whole twist, the rotation about the tool axis a sixth
        # coordinate; the run time eliminates it through the legs' constraint rows (methods/dependent.py)
        self.dependent = dependent_torsion(definition.platform_dof)
        self.free = list(range(6)) if self.dependent else [TWIST_AXES.index(c) for c in definition.platform_dof]
        self.trans = [i for i in self.free if i < 3]          # free translational rows of frame 0
        self.rot = [i - 3 for i in self.free if i >= 3]        # free rotation axes (0, 1, 2)
        self.n = len(self.free)
        self.legs, self.structures = [], []
        groups = definition.leg_structure_groups()
        for i, leg in enumerate(definition.legs):
            names = leg_names(i + 1)
            q = [sp.Symbol(f"Q{i}_{k}") for k in range(self.n_q)]
            self.loads.update({s: f"Q[{i}][{k}]" for k, s in enumerate(q)})
            self.legs.append(LegSymbols(
                rotation=sp.Matrix(3, 3, [self.sym[nm] for nm in names[:9]]),
                coupling=sp.Matrix([self.sym[nm] for nm in names[9:12]]),
                gravity=[self.sym[nm] for nm in names[12:15]],
                q=q, active=None if leg.active_joint is None else leg.active_joint - 1))     # None: passive
            self._add_leg_structure(i, groups[i], self.legs[-1])
            if self.full_frame:       # the left inverse of the leg's 6 × n frame matrix, computed at run time
                k_inv = sp.Matrix(self.n_q, FRAME_ROWS, lambda r, c: sp.Symbol(f"K{i}_{r}_{c}"))
                self.loads.update({k_inv[r, c]: f"K[{i}][{r * FRAME_ROWS + c}]"
                                   for r in range(self.n_q) for c in range(FRAME_ROWS)})
                self.legs[-1].frame_inverse = k_inv

    frame_signature = FRAME_SIGNATURE

    def _add_leg_structure(self, i, group, ls):
        """Leg ``i``'s own rows and links, and (first leg of its structure) the structure's generic
        rows and symbols: its own chain entries and links as ``c2_d_leg_s2``, ``m1_leg_s2``."""
        generic = own_generic_symbols(self.definition, i, group)
        mine = {g: self.sym[n] for g, n in zip(generic, own_leg_names(self.definition, i))}
        ls.group = group
        ls.own = {generic[g]: s for g, s in mine.items()}          # the structure's symbols -> this leg's
        ls.rows = leg_rows(self.definition, i, self.sym, mine)
        n_rows = len(self.definition.leg_chain(i))
        ls.frame_rows = leg_rows(self.definition, i, self.sym, mine, n_rows)    # all rows (full-frame legs)
        ls.links = leg_link_suffixes(self.definition, i)
        if group == len(self.structures):
            generic_g = {f"gA_{a}": sp.Symbol(f"gA_{a}") for a in "xyz"}
            self.structures.append(LegStructure(leg_rows(self.definition, i, self.sym, generic),
                                                leg_symbol(self.definition, i, self.sym, generic_g, generic),
                                                leg_rows(self.definition, i, self.sym, generic, n_rows)))

    def p(self, name):
        return self.sym[name]

    def body(self, suffix):
        """(m, first moment h, inertia about the frame origin) of a body, DynPar 2 symbols."""
        m, mx, my, mz, ixx, iyy, izz, ixy, ixz, iyz = (self.sym[n] for n in body_names(suffix))
        inertia = sp.Matrix([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        return m, sp.Matrix([mx, my, mz]), inertia

    def gravity(self):
        return sp.Matrix([self.sym["g_x"], self.sym["g_y"], self.sym["g_z"]])

    def use_parameter_form(self, form, dependent=()):
        """Emit in DynPar 1 (substituting m·r_S and Steiner for the DynPar 2 symbols, loaded from
        the DynPar 1 layout) or DynPar 3 (the regrouped-away DynPar 2 parameters set to zero)."""
        if form == 1:
            self.subs = dynpar1_substitution(self.definition)
            names1 = parameter_names(self.definition, 1)
            self.loads.update({sp.Symbol(n): f"P[{i}]" for i, n in enumerate(names1)})
        else:
            self.subs = {sp.Symbol(n): sp.Integer(0) for n in dependent}

    def emit(self, name, block, outputs, signature=SIGNATURE):
        subs = getattr(self, "subs", None)
        if subs:
            block.assignments = [(s, e.xreplace(subs)) for s, e in block.assignments]
            outputs = [sp.sympify(o).xreplace(subs) for o in outputs]
        py, _ = emit_function(name, signature, block, outputs, self.loads, (), _DUMMY_C, self.n_t)
        return py


class LegSymbols:
    """One leg's symbols: base rotation R_A, coupling point p_j, gravity in A, joints Q, active
    joint; its MDH ``rows`` 1 .. coupling joint, its link body suffixes ``links`` (``2``, or
    ``2_leg3`` for a leg's own links), its structure ``group`` and ``own``, the substitution of the
    structure's generic symbols by this leg's (empty for a symmetric robot)."""

    frame_inverse = None     # full-frame legs: n × 6 symbols of the run-time left inverse (argument K)

    def __init__(self, rotation, coupling, gravity, q, active):
        self.rotation, self.coupling, self.gravity, self.q, self.active = rotation, coupling, gravity, q, active


class LegStructure:
    """The generic leg of one leg structure: MDH ``rows`` 1 .. coupling joint with the structure's
    generic symbols, ``symbol(name)`` (build_leg_model's) of its link and gravity symbols, and
    ``frame_rows``, all its chain rows (the frame of full-frame legs)."""

    def __init__(self, rows, symbol, frame_rows):
        self.rows, self.symbol, self.frame_rows = rows, symbol, frame_rows


def generate_method(definition, method, euler=None, terms=False, parameters=2, dependent=()):
    """(Python source, op counts) of ``method`` for ``definition``.

    The source defines ``tau(sin, cos, sqrt, X, Q, P)`` and ``jacobian(sin, cos, sqrt, X, Q, P)``
    (row-major n×n); the meaning of X and of the outputs is the method's (see its module).
    ``counts`` is :func:`codegen.count_operations` of the source, plus ``seconds``.
    ``euler`` (constraint method only) overrides the definition's convention for z; ``terms``
    (constraint method only) adds ``dynamics_terms`` → M_z, c_z, g_z (eq. 3.27–3.29).
    Full-frame legs (``coupling_euler``): the source also defines ``leg_frames(sin, cos, sqrt, X, Q,
    P)`` (each leg's 6 × n frame matrix, row-major, legs concatenated; Q holds all chain joints),
    and ``tau``, ``jacobian`` and ``dynamics_terms`` take a seventh argument K, each leg's n × 6
    left inverse of its frame matrix (row-major), as :func:`evaluate_method` computes it.
    """
    if definition.redundant:     # their J_a is square and their tree efforts one per leg
        raise ArtifactError(f"{definition.name}: the {method} projection takes one actuator per DOF; actuation "
                            f"redundancy ({len(definition.actuators)} actuators for {definition.dof} DOF) is not "
                            "supported there (the main model solves it)")
    if method == "constraint" and dependent_torsion(definition.platform_dof) and (euler or definition.euler)[2] != "z":
        raise ArtifactError(f"{definition.name}: the constraint projection of a 3T2R platform needs an Euler "
                            f"convention whose last rotation is about z, the tool axis (not "
                            f"'{euler or definition.euler}'; e.g. euler='xyz')")
    t0 = time.perf_counter()
    setup = Setup(definition)
    if parameters != 2:
        setup.use_parameter_form(parameters, dependent)
    if method == "constraint":
        body = method_constraint.generate(setup, euler or definition.euler, terms)
    elif method == "newton_euler":
        if euler is not None or terms:
            raise ValueError("the newton_euler method takes the platform state as R, v, ω (no Euler convention) "
                             "and has no separate M, c, g")
        body = method_newton_euler.generate(setup)
    else:
        raise ValueError(f"unknown method {method!r} (known: {', '.join(METHODS)})")
    header = (f'"""Generated by pkm_dynamics.generator.methods: method {method!r} for robot {definition.name!r} '
              f'(structure {definition.structure_sha256()[:16]}). Do not edit."""\n\n')
    source = header + body
    counts = count_operations(source)
    counts["seconds"] = time.perf_counter() - t0
    return source, counts


_MODULES = {}


def load_method(definition, method, euler=None, terms=False, parameters=2, dependent=()):
    """The generated module of ``method`` (generated once per structure, method, convention, terms,
    parameter form)."""
    if method == "constraint":
        euler = euler or definition.euler
    key = (definition.structure_sha256(), definition.name, method, euler, bool(terms), parameters, tuple(dependent))
    if key not in _MODULES:
        source, counts = generate_method(definition, method, euler, terms, parameters, dependent)
        with tempfile.TemporaryDirectory(prefix=f"pkm_method_{definition.name}_") as folder:
            path = Path(folder) / f"{method}_functions.py"
            path.write_text(source)
            spec = importlib.util.spec_from_file_location(
                f"pkm_method_{definition.name}_{method}_{euler}_{int(terms)}_dynpar{parameters}", path)
            module = importlib.util.module_from_spec(spec)
            spec.loader.exec_module(module)
        module.source = source
        module.operation_counts = counts
        _MODULES[key] = module
    return _MODULES[key]


# ---- run time ---------------------------------------------------------------------------------


def matrix_to_euler(r, convention):
    """Euler angles (a, b, c) with R = R_i(a) R_j(b) R_k(c) (moving axes), any of the 12 conventions."""
    if convention not in EULER_CONVENTIONS:
        raise ValueError(f"unknown Euler convention '{convention}'")
    r = np.asarray(r, dtype=float)
    i, j, k3 = ("xyz".index(c) for c in convention)
    if i != k3:                       # Tait–Bryan: R[i, k] = s sin b
        k = k3
        s = 1.0 if (j - i) % 3 == 1 else -1.0
        b = math.asin(max(-1.0, min(1.0, s * r[i, k])))
        a = math.atan2(-s * r[j, k], r[k, k])
        c = math.atan2(-s * r[i, j], r[i, i])
    else:                             # proper Euler: R[i, i] = cos b
        k = 3 - i - j
        s = 1.0 if (j - i) % 3 == 1 else -1.0
        b = math.atan2(math.hypot(r[i, j], r[i, k]), r[i, i])
        a = math.atan2(r[j, i], -s * r[k, i])
        c = math.atan2(r[i, j], s * r[i, k])
    return np.array([a, b, c])


def euler_rate_matrix(angles, convention):
    """T(φ) with ω = T(φ) φ̇, ω in frame 0: the axes e_a1, R_a1 e_a2, R_a1 R_a2 e_a3."""
    e = np.eye(3)
    r1 = axis_rotation(convention[0], angles[0])
    r12 = r1 @ axis_rotation(convention[1], angles[1])
    return np.column_stack([e["xyz".index(convention[0])], r1 @ e["xyz".index(convention[1])],
                            r12 @ e["xyz".index(convention[2])]])


def minimal_state(definition, position, quaternion_xyzw, v, w, a, dw, euler=None):
    """X = (z, ż, z̈) of the constraint method from a state in the conventions of robot-definition.md."""
    euler = euler or definition.euler
    free = [TWIST_AXES.index(c) for c in definition.platform_dof]
    trans = [i for i in free if i < 3]
    rot = [i - 3 for i in free if i >= 3]
    rm = quaternion_to_matrix(np.asarray(quaternion_xyzw, float) / np.linalg.norm(quaternion_xyzw))
    pos, v, w, a, dw = (np.asarray(x, float) for x in (position, v, w, a, dw))
    if len(rot) == 3 or dependent_torsion(definition.platform_dof):     # 3T2R: φ3 about the tool axis
        phi = matrix_to_euler(rm, euler)
        t = euler_rate_matrix(phi, euler)
        phid = np.linalg.solve(t, w)
        # Ṫ φ̇ = (ω1 × t2) φ̇2 + (ω12 × t3) φ̇3 with ω1 = t1 φ̇1, ω12 = ω1 + t2 φ̇2
        w1 = t[:, 0] * phid[0]
        w12 = w1 + t[:, 1] * phid[1]
        tdot = np.cross(w1, t[:, 1]) * phid[1] + np.cross(w12, t[:, 2]) * phid[2]
        phidd = np.linalg.solve(t, dw - tdot)
    elif rot == [2]:
        phi, phid, phidd = [math.atan2(rm[1, 0], rm[0, 0])], [w[2]], [dw[2]]
    else:
        phi, phid, phidd = [], [], []
    z = [pos[i] for i in trans] + list(phi)
    zd = [v[i] for i in trans] + list(phid)
    zdd = [a[i] for i in trans] + list(phidd)
    return [float(x) for x in z + zd + zdd]


def frame_inverses(definition, module, x, q, params):
    """Each full-frame leg's left inverse (n × 6, row-major) of the frame matrix that the method's
    ``leg_frames`` returns at the joints ``q``: the Moore–Penrose inverse (rank n on the platform's
    DOF manifold, so it is the exact left inverse there)."""
    _, pinvs = method_dependent.leg_frame_matrices(module, x, q, params, definition.n_chain_joints)
    return [[float(v) for v in p.ravel()] for p in pinvs]


def evaluate_method(definition, values, method, position, quaternion_xyzw, linear_velocity=(0, 0, 0),
                    angular_velocity=(0, 0, 0), linear_acceleration=(0, 0, 0), angular_acceleration=(0, 0, 0),
                    leg_joint_positions=None, euler=None, parameters=2, base_parameters=None, terms=False):
    """Actuator efforts τ_a of one state by ``method``; ``leg_joint_positions`` (n_legs × n_t) from the IK
    (full-frame legs: all chain joints, n_legs × n).

    ``terms`` (constraint method) evaluates with the module that also holds ``dynamics_terms`` (the
    same ``tau``), so one generation serves both.

    ``parameters`` 1 or 2 evaluates the code of that form with ``values``; 3 needs
    ``base_parameters`` (name -> value, e.g. ``load_model(..., parameters=3).base_parameters``).

    constraint:   τ_a = (J_z^{qa})⁻ᵀ τ_z (numeric solve);
    newton_euler: τ_a = τ_a,tree + (J_s^{qa})⁻ᵀ y with y = w_P + Σ_j J_s^{qp_j ᵀ} τ_p,j (numeric solve).

    3T2R platforms: ``quaternion_xyzw`` is the closed orientation R = R_in Rz(ψ) and
    ``leg_joint_positions`` all chain joints on that loop closure (e.g. the Pinocchio reference's,
    test/pkm_reference/tool_axis_reference.py); the angular velocity and acceleration are the tool
    axis' ω_in = z × ż and ω̇_in = z × z̈, as the main model takes them. Each method solves the
    dependent rates itself and reduces its six rows to the five free ones (methods/dependent.py).
    """
    module, params, q, state, rm = _prepared(definition, values, method, position, quaternion_xyzw, linear_velocity,
                                             linear_acceleration, leg_joint_positions, euler, parameters,
                                             base_parameters, terms)
    n = definition.dof
    if dependent_torsion(definition.platform_dof):      # 3T2R: the six rows reduced by T (methods/dependent.py)
        closed = method_dependent.evaluate(method, module, params, q, definition.n_chain_joints, state, rm,
                                           angular_velocity, angular_acceleration)
        return method_dependent.efforts(method, closed)
    x = state(angular_velocity, angular_acceleration)
    extra = (frame_inverses(definition, module, x, q, params),) if definition.full_frame else ()
    tau = np.array(module.tau(math.sin, math.cos, math.sqrt, x, q, params, *extra), dtype=float)
    jac = np.array(module.jacobian(math.sin, math.cos, math.sqrt, x, q, params, *extra), dtype=float).reshape(n, n)
    if method == "constraint":
        return np.linalg.solve(jac.T, tau)
    n_tree = sum(1 for leg in definition.legs if leg.active_joints)     # one per leg; a passive leg has none
    return tau[:n_tree] + np.linalg.solve(jac.T, tau[n_tree:])


def dependent_terms(definition, values, position, quaternion_xyzw, linear_velocity, angular_velocity,
                    leg_joint_positions, euler=None):
    """3T2R, constraint method: (M, c, g, J) of the five free coordinates z_f = (r_P, φ1, φ2), τ_f = M z̈_f
    + c + g = Tᵀ τ_z (eq. 3.27–3.29 with the dependent φ3 eliminated) and q̇_a = J ż_f, so
    τ_a = J⁻ᵀ τ_f; the state as for :func:`evaluate_method`."""
    if not dependent_torsion(definition.platform_dof):
        raise ValueError(f"{definition.name}: dependent_terms is for 3T2R platforms; the module's dynamics_terms "
                         "gives M_z, c_z, g_z of the others")
    module, params, q, state, rm = _prepared(definition, values, "constraint", position, quaternion_xyzw,
                                             linear_velocity, (0, 0, 0), leg_joint_positions, euler, 2, None, True)
    closed = method_dependent.evaluate("constraint", module, params, q, definition.n_chain_joints, state, rm,
                                       angular_velocity, (0, 0, 0))
    return (*method_dependent.reduced_terms(module, params, q, closed), closed.jacobian @ closed.twist_map)


def _prepared(definition, values, method, position, quaternion_xyzw, linear_velocity, linear_acceleration,
              leg_joint_positions, euler, parameters, base_parameters, terms):
    """(module, parameter vector, Q, state(ω, ω̇) -> the method's X, R) of one evaluation."""
    if leg_joint_positions is None:
        raise ValueError("leg_joint_positions are required (the main model's IK: "
                         "load_model(...).inverse_dynamics(...).leg_joint_positions)")
    q = [[float(x) for x in row] for row in np.asarray(leg_joint_positions, float)]
    if definition.full_frame and any(len(row) != definition.n_chain_joints for row in q):
        raise ValueError(f"{definition.name}: full-frame legs need all {definition.n_chain_joints} chain joints of "
                         "every leg in leg_joint_positions (e.g. the Pinocchio reference's leg IK)")
    vals = parameter_values(definition, values)
    dependent = ()
    if parameters == 3:
        dependent = tuple(n for n in regressor_names(definition) if n not in base_parameters)
        vals.update({n: 0.0 for n in dependent})
        vals.update(base_parameters)
    module = load_method(definition, method, euler, terms, parameters=parameters, dependent=dependent)
    params = parameter_vector(parameter_names(definition, 1 if parameters == 1 else 2), vals)
    rm = quaternion_to_matrix(np.asarray(quaternion_xyzw, float) / np.linalg.norm(quaternion_xyzw))

    def state(w, dw):        # the method's X at the angular velocity w and acceleration dw
        if method == "constraint":
            return minimal_state(definition, position, quaternion_xyzw, linear_velocity, w, linear_acceleration, dw,
                                 euler)
        return [float(v) for v in list(rm.ravel()) + [*linear_velocity, *w, *linear_acceleration, *dw]]

    return module, params, q, state, rm
