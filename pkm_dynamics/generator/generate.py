"""Definition -> generated NumPy/Python module + model.json: the artifact writer.

Pipeline (docs/method.md): leg model once (leg_model.py) -> per-leg projection and platform dynamics
(projection.py) -> CSE'd straight-line code (codegen.py) -> artifact folder (format in
artifact.py). Never imports the runtime (model.py): the base-parameter analysis evaluates the
just-generated functions through base_parameters.GeneratedFunctions.

Deterministic: the same definition gives the same bytes in every file except provenance.json
(creation time and durations). Concurrent-safe: each run writes a private sibling folder, then,
under a lock on the model dir, either finds an equal verified artifact already in place (and
drops its own) or renames its folder in; folders of killed runs are removed on the next run.
"""

import datetime
import fcntl
import hashlib
import json
import os
from pathlib import Path
import secrets
import shutil
import time

import numpy as np
import sympy as sp

from pkm_dynamics.artifact.base_parameters import (describe_groupings, GeneratedFunctions, generic_gravity,
                                                   grouping_texts, independent_columns, regrouping, sample_count,
                                                   symbolic_groupings)
from pkm_dynamics.artifact.format import (actuation_fields, artifact_dir, ARTIFACT_FORMAT, ArtifactError, exec_verified,
                                          geometry_sha256, manifest_text, MODEL_FILE, MODULE_FILE, PROVENANCE_FILE,
                                          read_manifest, read_verified, regressor_names, seal)
from pkm_dynamics.core.checks import dependent_torsion, modelled_axes
from pkm_dynamics.core.errors import PkmDynamicsError
from pkm_dynamics.core.version import __version__
from pkm_dynamics.definition.parameters import (LEG_BLOCK, leg_function_suffix, leg_names, leg_offset,
                                                own_leg_names, parameter_names, parameter_values)
from pkm_dynamics.generator import codegen, csource, full_frame, projection
from pkm_dynamics.generator.leg_structures import (group_leg_model, leg_link_names, leg_rows,
                                                   own_dynpar1_substitution, own_generic_symbols)
from pkm_dynamics.generator.parameter_forms import dynpar1_substitution

_GENERIC_LEG = [n.replace("RA1_", "RA_").replace("pK1_", "pK_").replace("gA1_", "gA_") for n in leg_names(1)]
SIG_LEG = "sin, cos, sqrt, q, X, P, o"
SIG_TOP = "sin, cos, sqrt, X, Q, P"
C_SIG_IK = "static void leg_ik(const double *q, const double *P, double *out)"
C_SIG_LEG = "static void {}(const double *q, const double *X, const double *P, int o, double *out)"
C_SIG_TOP = "static void {}(const double *X, const double *Q, const double *P, double *out)"
# the evaluator's hot path (τ_s, J_s^qa) also takes B⁻¹ of every leg (B: per leg NT*NT, row-major),
# the inverse its IK formed for the leg condition check: each leg Jacobian is inverted once per call
SIG_LEG_B = "sin, cos, sqrt, q, B, X, P, o"
SIG_TOP_B = "sin, cos, sqrt, X, Q, B, P"
C_SIG_LEG_B = "static void {}(const double *q, const double *B, const double *X, const double *P, int o, double *out)"
C_SIG_TOP_B = "static void {}(const double *X, const double *Q, const double *B, const double *P, double *out)"


def generate_model(definition, model_dir=None, fold_values=False, values=None, parameters=2):
    """Generate the model of ``definition``; returns the artifact folder (a Path).

    ``parameters`` is the dynamics parameter form: 1 (mass, CoM, inertia about the CoM),
    2 (mass, first moment, inertia about the frame origin; the default), 3 (base parameters).
    """
    t0 = time.perf_counter()
    if parameters not in (1, 2, 3):
        raise ValueError(f"parameters must be 1, 2 or 3, got {parameters!r}")
    if parameters == 3 and fold_values:
        raise ValueError("--fold-values bakes DynPar 2 values in; it cannot be combined with --parameters 3")
    values = values or definition.values()
    names = parameter_names(definition, 1 if parameters == 1 else 2)
    numbers = parameter_values(definition, values)
    base, base_source = base_parameter_analysis(definition, names) if parameters == 3 else (None, "")
    source, c_source, counts = build_source(definition, names, numbers if fold_values else None, form=parameters,
                                            dependent=base["dependent"] if base else ())
    source += base_source
    target = artifact_dir(definition, model_dir, values.sha256() if fold_values else None, parameters)
    actuation = actuation_fields(definition)
    info = {
        "artifact_format": ARTIFACT_FORMAT,
        "robot": definition.name,
        "description": definition.description,
        "structure_sha256": definition.structure_sha256(),
        "values_sha256": values.sha256(),
        "folded_values": bool(fold_values),
        "generator_version": __version__,
        "sympy_version": sp.__version__,
        "dof": definition.dof,
        "platform_dof": list(definition.platform_dof),
        "n_legs": len(definition.legs),
        "n_leg_joints": definition.n_leg_joints,
        "active_joints": actuation["active_joints"],
        "actuator_names": definition.actuator_names,
        "actuator_types": actuation["actuator_types"],
        "parameters": names,
        "parameter_form": parameters,
        "regressor_parameters": regressor_names(definition),
        "base_parameters": base,
        "module": MODULE_FILE,
        "module_sha256": hashlib.sha256(source.encode()).hexdigest(),
        "operation_counts": {
            "platform_wrench": counts["platform_wrench"]["weighted"],
            "inverse_jacobian": counts["inverse_jacobian"]["weighted"],
            "dynamics_terms": counts["dynamics_terms"]["weighted"],
            "leg_ik": counts["leg_ik"]["weighted"],
            "weights": "+- 1, * 1, / 4, sin/cos/sqrt 10, assignment 1 (Job 2018, Table 5.7)",
            "per_function": {k: {kk: vv for kk, vv in v.items() if kk != "calls"} | {"calls": v["calls"]}
                             for k, v in counts.items()},
        },
    }
    provenance = {"created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
                  "generation_seconds": round(time.perf_counter() - t0, 3)}
    _write_atomically(target, source, info, c_source, provenance)
    return target


def base_parameter_analysis(definition, names, n_value_sets=3, seed=1234):
    """Independent regressor columns of a structure (random states, dimensionings, gravity) and the
    source of the generated regrouping function ``base_parameters(C, B)``: (info dict, source)."""
    reg = regressor_names(definition)
    layout = parameter_names(definition, 2)
    source = build_source(definition, layout)[0]
    module = exec_verified(source.encode(), f"pkm_analysis_{definition.name}")

    def functions_at(values):
        return GeneratedFunctions(module, definition, values, layout)

    rng = np.random.default_rng(seed)
    order = _preference(reg)
    n_states = sample_count(definition, len(reg))
    sets = []       # β depends on the values: analyse each random dimensioning on its own
    for _ in range(n_value_sets):
        for _ in range(20):
            consts = {c: v * rng.uniform(0.9, 1.1) for c, v in definition.constants.items()}
            try:
                y = functions_at(definition.values(constants=consts, gravity=generic_gravity(rng))
                                 ).regressor_samples(n_states, rng)
                break
            except PkmDynamicsError:       # another random dimensioning
                continue
        sets.append(independent_columns(y, order))
    if any(s != sets[0] for s in sets):
        raise RuntimeError(f"{definition.name}: the independent regressor columns differ between random "
                           f"dimensionings ({sets}); the structure has no generic base-parameter set")
    independent = sets[0]
    beta, dependent, resid = regrouping(functions_at(definition.values(gravity=generic_gravity(rng))
                                                     ).regressor_samples(n_states, rng), independent)
    ind_names = [reg[i] for i in independent]
    dep_names = [reg[i] for i in dependent]
    groupings, all_symbolic = symbolic_groupings(functions_at, definition, reg, ind_names)
    nonzero = np.linalg.norm(y, axis=0) > 0
    sv = np.linalg.svd(y[:, nonzero] / np.linalg.norm(y[:, nonzero], axis=0), compute_uv=False)
    rank_full = int(np.sum(sv > 1e-9 * sv[0] * np.sqrt(nonzero.sum())))
    info = {"count": len(independent), "of": len(reg), "rank_full": rank_full,
            "independent": ind_names, "dependent": dep_names,
            "groupings": grouping_texts(ind_names, groupings), "groupings_symbolic": all_symbolic,
            "groupings_at_definition_values": describe_groupings(ind_names, dep_names, beta),
            "regrouping_residual": float(f"{resid:.3g}"),
            "constants": sorted(definition.constants), "geometry_sha256": geometry_sha256(definition),
            "function": None}
    if not all_symbolic:
        return info, ""
    info["function"] = "base_parameters"
    return info, "\n\n" + regrouping_source(ind_names, groupings, info["constants"], reg)


def regrouping_source(independent, groupings, constants, reg):
    """Python source of ``base_parameters(C, B)``: p_base from the constants C (in ``constants``
    order) and the DynPar 2 values B (regressor order), the fitted symbolic regrouping."""
    c_sym = {c: sp.Symbol(f"C_{c}") for c in constants}
    b_sym = {n: sp.Symbol(f"B_{n}") for n in reg}
    outputs = []
    for name, terms in zip(independent, groupings):
        expr = b_sym[name]
        for dep, sign, coef, exps in terms:
            mono = sp.Rational(coef.numerator, coef.denominator)
            for c, e in sorted(exps.items()):
                mono = mono * c_sym[c] ** e
            expr = expr + sign * mono * b_sym[dep]
        outputs.append(expr)
    loads = {**{s: f"C[{k}]" for k, s in enumerate(c_sym.values())},
             **{s: f"B[{k}]" for k, s in enumerate(b_sym.values())}}
    c_signature = "static void base_parameters(const double *C, const double *B, double *out)"
    py, _ = codegen.emit_function("base_parameters", "C, B", codegen.Block("b"), outputs, loads,
                                  c_signature=c_signature)
    return py


def _preference(reg):
    """Keep the platform's parameters, then links from the base outwards; within a body the
    ones Khalil's rules keep (XX, XY, XZ, YZ, ZZ, MX, MY) before YY, MZ, M."""
    within = ["Ixx", "Ixy", "Ixz", "Iyz", "Izz", "mx", "my", "Iyy", "mz", "m"]
    bodies = sorted({n.lstrip("mxyzIXYZ") or n for n in reg}, key=lambda b: (b != "P", b))
    order = []
    for b in bodies:
        order += [reg.index(f"{p}{b}") for p in within if f"{p}{b}" in reg]
    return order


def build_source(definition, names, numbers=None, form=2, dependent=(), inverse_input=True):
    """Python and C source of the model and its op counts.

    ``names`` is the parameter layout; ``numbers`` folds the values in; ``form`` is the dynamics
    parameter form (1, 2 or 3) and ``dependent`` the DynPar 2 parameters that the base parameters
    (form 3) regroup away (set to zero in the code). ``inverse_input``: platform_wrench and
    inverse_jacobian take the legs' B⁻¹ from the IK (argument B, the artifact's form); False
    forms it symbolically from Q alone (what `pkm-dynamics report` counts beside Job 2018, whose
    τ takes only the leg joints).
    """
    src = _SourceBuilder(definition, names, numbers, form, dependent, inverse_input)
    src.leg_functions()
    src.platform_wrench()
    src.inverse_jacobian()
    src.dynamics_terms()
    src.regressors(form, dependent)
    source = src.header() + "\n\n".join(src.py_parts)
    c_source = csource.c_module(definition, src.c_parts)
    return source, c_source, codegen.count_operations(source)


def _check_redundant_legs(definition):
    """Actuation redundancy runs on full-frame legs and on asymmetric legs (the C evaluator
    artifact/c/pkm_redundant_legs.c), not on legs that are both."""
    if definition.redundant and definition.full_frame and definition.asymmetric:
        raise ArtifactError(f"{definition.name}: actuation redundancy together with asymmetric full-frame legs "
                            "(per-leg structure and coupling_euler) is not supported by the generator yet")


class _SourceBuilder:
    """The symbols, loads and emitted parts of one generated model (what every function shares)."""

    def __init__(self, definition, names, numbers, form, dependent, inverse_input):
        self.definition, self.numbers, self.inverse_input = definition, numbers, inverse_input
        index = {n: i for i, n in enumerate(names)}
        self.shared = shared = {n: sp.Symbol(n) for n in parameter_names(definition, 2)}
        self.layout = {n: sp.Symbol(n) for n in names}
        if form == 1:
            self.param_subs = dynpar1_substitution(definition)
        else:
            self.param_subs = {sp.Symbol(n): sp.Integer(0) for n in dependent}
        self.generic_leg = generic_leg = {n: sp.Symbol(n) for n in _GENERIC_LEG}
        self.n_t = n_t = definition.n_leg_joints
        self.groups = definition.leg_structure_groups()
        if definition.asymmetric and dependent_torsion(definition.platform_dof):
            raise ArtifactError(f"{definition.name}: asymmetric 3T2R platforms (per-leg structure with the rotation "
                                "about the tool axis dependent) are not supported by the generator yet")
        _check_redundant_legs(definition)
        self.own_generic = [own_generic_symbols(definition, self.groups.index(g), g)
                            for g in range(max(self.groups, default=0) + 1)]
        # the layout's form of them (DynPar 1: rSx1_leg_s2, ...), which the loads and folds read
        self.own_layout = [own_generic_symbols(definition, self.groups.index(g), g, form if form == 1 else 2)
                           for g in range(len(self.own_generic))]
        if form == 1:
            self.param_subs.update(own_dynpar1_substitution(self.own_generic, self.own_layout))
        self.leg_models = [group_leg_model(definition, self.groups.index(g), shared, generic_leg, self.own_generic[g])
                           for g in range(len(self.own_generic))]
        self.leg = leg = self.leg_models[0]
        # 3T2R: all six twist rows (the dependent rotation about the tool axis moves the platform);
        # the runtime reduces them to the five free coordinates (runtime/dependent_torsion.py)
        self.state = projection.State(modelled_axes(definition.platform_dof))
        self.n = len(self.state.free)
        loads_shared = {s: f"P[{index[nm]}]" for nm, s in self.layout.items()}
        loads_leg = {s: f"P[o + {k}]" for k, s in enumerate(generic_leg.values())}
        for own in self.own_layout:     # a leg's own parameters follow its LEG_BLOCK
            loads_leg.update({s: f"P[o + {LEG_BLOCK + k}]" for k, s in enumerate(own.values())})
        # full-frame legs: the frame kinematics of each leg structure's whole chain (the same joint symbols)
        self.frames = [_frame_kinematics(definition, self.groups.index(g), shared, self.own_generic[g], n_t)
                       if definition.full_frame else None for g in range(len(self.own_generic))]
        self.frame = frame = self.frames[0]
        loads_q = {s: f"q[{k}]" for k, s in enumerate(leg.q if frame is None else frame.q)}
        if frame is None:
            self.b_inv, loads_b = projection.leg_inverse_symbols(n_t)
        else:
            self.b_inv, loads_b = full_frame.frame_inverse_symbols(len(frame.q))
        self.signatures = (SIG_LEG_B, C_SIG_LEG_B, SIG_TOP_B, C_SIG_TOP_B) if inverse_input \
            else (SIG_LEG, C_SIG_LEG, SIG_TOP, C_SIG_TOP)
        if not inverse_input:
            if frame is not None:
                raise ArtifactError(f"{definition.name}: full-frame legs take J_B⁺ from the IK; there is no form "
                                    "without it")
            self.b_inv = None
        self.loads = {**self.state.loads, **loads_shared, **loads_leg, **loads_q, **loads_b}
        self.py_parts, self.c_parts = [], []
        # C: per leg n_t joints and B⁻¹ (n_t²), or all chain joints and J_B⁺ (6 per joint) for full-frame legs
        self.c_leg_layout = (n_t,) if frame is None else (len(frame.q), full_frame.FRAME_ROWS * len(frame.q))
        self.reg_names = regressor_names(definition)
        self.n_link_params = 10 * n_t        # link columns of one leg
        # the top-level terms of full-frame legs take J_B⁺ from the IK too
        self.terms_signatures = (SIG_TOP, C_SIG_TOP) if frame is None else (SIG_TOP_B, C_SIG_TOP_B)

    def leg_parameter(self, name):
        return self.generic_leg[name]

    def fold_map(self, leg_index=None):
        if self.numbers is None:
            return None
        m = {s: sp.Float(self.numbers[nm]) for nm, s in self.layout.items()}
        if leg_index is not None:
            for g, real in zip(self.generic_leg.values(), leg_names(leg_index + 1)):
                m[g] = sp.Float(self.numbers[real])
            for form, own in ((2, self.own_generic), (1, self.own_layout)):
                real_names = own_leg_names(self.definition, leg_index, form)
                for g, real in zip(own[self.groups[leg_index]].values(), real_names):
                    m[g] = sp.Float(self.numbers[real])
        return m

    def group_suffix(self, group):
        return leg_function_suffix(group)

    def emit(self, name, signature, block, outputs, calls=(), leg_index=None, c_signature=None):
        for subs in (self.param_subs, self.fold_map(leg_index)):
            if subs:
                block.assignments = [(s, e.xreplace(subs)) for s, e in block.assignments]
                outputs = [sp.sympify(o).xreplace(subs) for o in outputs]
        py, c = codegen.emit_function(name, signature, block, outputs, self.loads, calls, c_signature,
                                      *self.c_leg_layout)
        self.py_parts.append(py)
        self.c_parts.append(c)

    def call(self, fn, i, outs, inverse=False):
        if self.numbers is None:
            return codegen.Call(fn + self.group_suffix(self.groups[i]), i, leg_offset(self.definition, i), outs,
                                inverse)
        return codegen.Call(f"{fn}_{i + 1}", i, 0, outs, inverse)

    def leg_ik_functions(self):
        """``leg_ik`` per leg structure; one whose own chain has values also takes the leg's offset o."""
        for g, leg in enumerate(self.leg_models):
            name = "leg_ik" + self.group_suffix(g)
            offset = bool(self.definition.leg_chain_value_entries(self.groups.index(g)))
            self.emit(name, "sin, cos, sqrt, q, P" + (", o" if offset else ""), codegen.Block("k"),
                      list(leg.coupling_point) + list(leg.jacobian),
                      c_signature=C_SIG_IK.replace("leg_ik", name).replace("*P,", "*P, int o," if offset else "*P,"))

    def leg_variants(self):
        """(function suffix, leg index or None, leg model, leg link parameters, active joints, frame
        kinematics or None) per generated leg model: one per leg structure at parameter offset o, or
        one per leg when folded."""
        d = self.definition
        if self.numbers is None:
            out = []
            for g, leg in enumerate(self.leg_models):
                legs = [i for i, k in enumerate(self.groups) if k == g]
                out.append((self.group_suffix(g), None, leg, self._link_symbols(legs[0]),
                            sorted({a for i in legs for a in d.legs[i].active_joints}), self.frames[g]))
            return out
        return [(f"_{v + 1}", v, self.leg_models[self.groups[v]], self._link_symbols(v),
                 list(d.legs[v].active_joints), self.frames[self.groups[v]])
                for v in range(len(d.legs))]

    def _link_symbols(self, i):
        """The DynPar 2 link symbols leg ``i``'s generated leg model reads (shared or its structure's own)."""
        own = self.own_generic[self.groups[i]]
        return [own.get(nm, self.shared.get(nm)) for nm in leg_link_names(self.definition, i, generic=True)]

    def leg_functions(self):
        """leg_ik, then per leg model (one generic leg per leg structure at parameter offset o, or one
        per leg when the values are folded) its wrench, active Jacobian rows, M/c/g and regressor."""
        definition, st, lp = self.definition, self.state, self.leg_parameter
        sig_leg, c_sig_leg = self.signatures[:2]
        self.leg_ik_functions()
        for sfx, v, leg, link_params, actives, frame in self.leg_variants():
            if frame is not None:
                _full_frame_leg_functions(self.emit, sfx, v, definition, st, leg, frame, lp, self.b_inv, actives,
                                          link_params)
                continue
            b = codegen.Block("t")
            wrench, qd, qdd = projection.leg_wrench_block(b, st, leg, lp, self.b_inv)
            self.emit(f"_leg_wrench{sfx}", sig_leg, b, wrench + qd + qdd, leg_index=v,
                      c_signature=c_sig_leg.format(f"_leg_wrench{sfx}"))
            for a in actives:
                b = codegen.Block("t")
                self.emit(f"_leg_jrow_a{a}{sfx}", sig_leg, b,
                          projection.leg_jacobian_row_block(b, st, leg, lp, a, self.b_inv),
                          leg_index=v, c_signature=c_sig_leg.format(f"_leg_jrow_a{a}{sfx}"))
            b = codegen.Block("t")
            mass, cor, grav = projection.leg_terms_block(b, st, leg, lp)
            self.emit(f"_leg_terms{sfx}", SIG_LEG, b, [x for row in mass.tolist() for x in row] + cor + grav,
                      leg_index=v, c_signature=C_SIG_LEG.format(f"_leg_terms{sfx}"))
            b = codegen.Block("t")
            y = projection.leg_regressor_block(b, st, leg, lp, link_params)
            self.emit(f"_leg_regressor{sfx}", SIG_LEG, b, [x for row in y for x in row], leg_index=v,
                      c_signature=C_SIG_LEG.format(f"_leg_regressor{sfx}"))

    def platform_wrench(self):
        """τ_s = τ_P + Σ J_s^{qj ᵀ} τ_j  (eq. 3.48), with the leg rates q̇_j, q̈_j."""
        n, n_t = self.n, self.n_t
        sig_top, c_sig_top = self.signatures[2:]
        b = codegen.Block("p")
        plat = projection.platform_wrench_block(b, self.state, lambda s: self.shared[s])
        calls, wsum, qds, qdds = [], list(plat), [], []
        for i in range(len(self.definition.legs)):
            w = [f"w{i}_{k}" for k in range(n)]
            qd = [f"qd{i}_{k}" for k in range(n_t)]
            qdd = [f"qdd{i}_{k}" for k in range(n_t)]
            calls.append(self.call("_leg_wrench", i, w + qd + qdd, inverse=self.inverse_input))
            wsum = [acc + sp.Symbol(x) for acc, x in zip(wsum, w)]
            qds += [sp.Symbol(x) for x in qd]
            qdds += [sp.Symbol(x) for x in qdd]
        self.emit("platform_wrench", sig_top, b, wsum + qds + qdds, calls,
                  c_signature=c_sig_top.format("platform_wrench"))

    def inverse_jacobian(self):
        """J_s^{qa}: the active rows of every leg (eq. 3.45/3.46), one per actuator (n_a x n: tall for
        actuation redundancy; the names of a leg's first actuator are those of one actuator per leg)."""
        sig_top, c_sig_top = self.signatures[2:]
        b = codegen.Block("p")
        calls, rows_out = [], []
        for i, lg in enumerate(self.definition.legs):
            for k, a in enumerate(lg.active_joints):
                outs = [f"j{i}_{c}" if k == 0 else f"j{i}a{a}_{c}" for c in range(self.n)]
                calls.append(self.call(f"_leg_jrow_a{a}", i, outs, inverse=self.inverse_input))
                rows_out += [sp.Symbol(x) for x in outs]
        self.emit("inverse_jacobian", sig_top, b, rows_out, calls, c_signature=c_sig_top.format("inverse_jacobian"))

    def dynamics_terms(self):
        """Explicit M, c, g in quasi-coordinates (eq. 3.49–3.52)."""
        n = self.n
        b = codegen.Block("p")
        mass, cor, grav = projection.platform_terms_block(b, self.state, lambda s: self.shared[s])
        m_acc = [x for row in mass for x in row]
        calls = []
        for i in range(len(self.definition.legs)):
            mo = [f"m{i}_{k}" for k in range(n * n)]
            co = [f"c{i}_{k}" for k in range(n)]
            go = [f"g{i}_{k}" for k in range(n)]
            calls.append(self.call("_leg_terms", i, mo + co + go, inverse=self.frame is not None))
            m_acc = [a + sp.Symbol(x) for a, x in zip(m_acc, mo)]
            cor = [a + sp.Symbol(x) for a, x in zip(cor, co)]
            grav = [a + sp.Symbol(x) for a, x in zip(grav, go)]
        top, c_top = self.terms_signatures
        self.emit("dynamics_terms", top, b, m_acc + cor + grav, calls, c_signature=c_top.format("dynamics_terms"))

    def _regressor_rows(self):
        """Y of τ_s = Y p: DynPar 2 columns, the links shared by the legs, then the platform."""
        n, n_link = self.n, self.n_link_params
        b = codegen.Block("p")
        y_plat = projection.platform_regressor_block(b, self.state, lambda s: self.shared[s],
                                                     [self.shared[nm] for nm in self.reg_names[-10:]])
        rows, calls = [[0] * (len(self.reg_names) - 10) + list(row) for row in y_plat], []
        column = {nm: c for c, nm in enumerate(self.reg_names)}
        for i in range(len(self.definition.legs)):
            outs = [f"y{i}_{k}" for k in range(n * n_link)]
            calls.append(self.call("_leg_regressor", i, outs, inverse=self.frame is not None))
            cols = [column[nm] for nm in leg_link_names(self.definition, i)]     # its links' columns
            for r in range(n):
                for c in range(n_link):
                    rows[r][cols[c]] = rows[r][cols[c]] + sp.Symbol(outs[r * n_link + c])
        return b, rows, calls

    def regressors(self, form, dependent):
        """The regressor, and for DynPar 3 the base regressor Y_b (τ_s = Y_b p_base)."""
        top, c_top = self.terms_signatures
        b, rows, calls = self._regressor_rows()
        self.emit("regressor", top, b, [x for row in rows for x in row], calls, c_signature=c_top.format("regressor"))
        if form == 3:
            keep = [c for c, nm in enumerate(self.reg_names) if nm not in set(dependent)]
            b, rows, calls = self._regressor_rows()
            self.emit("base_regressor", top, b, [rows[r][c] for r in range(self.n) for c in keep], calls,
                      c_signature=c_top.format("base_regressor"))

    def header(self):
        definition = self.definition
        return (f'"""Generated by pkm_dynamics {__version__} for robot {definition.name!r} '
                f"(structure {definition.structure_sha256()[:16]}). Do not edit.\n\n"
                "Functions take sin, cos, sqrt (math.* for one state, numpy.* for a batch), the state X\n"
                "(R row-major, v, w, a, dw in frame 0), the leg joints Q and the parameter vector P;\n"
                "platform_wrench and inverse_jacobian also B, per leg B^-1 (row-major) of the IK's free-row\n"
                + ("leg Jacobian B = S_t R_A dx_K/dq at Q.\n" if self.frame is None else
                   "leg Jacobian B = S_t R_A dx_K/dq at Q (full-frame legs: Q all chain joints, B per leg\n"
                   "J_B^+ (n x 6, row-major) of the last frame's Jacobian, also for dynamics_terms and regressor).\n")
                + '"""\n\n')


def _frame_kinematics(definition, i, shared, own, m):
    """Frame kinematics (full_frame.frame_kinematics) of all chain rows of full-frame leg ``i``'s
    structure (its own chain's values from ``own``, a shared chain's from ``shared``)."""
    return full_frame.frame_kinematics(leg_rows(definition, i, shared, own, len(definition.leg_chain(i))), m)


def _full_frame_leg_functions(emit, sfx, v, definition, st, leg, frame, lp, k_inv, actives, link_params):
    """The leg functions of a full-frame leg (generator/full_frame.py); all take J_B⁺ (argument B)."""
    b = codegen.Block("t")
    wrench, qd, qdd = full_frame.leg_wrench_block(b, st, leg, frame, lp, k_inv)
    emit(f"_leg_wrench{sfx}", SIG_LEG_B, b, wrench + qd + qdd, leg_index=v,
         c_signature=C_SIG_LEG_B.format(f"_leg_wrench{sfx}"))
    for a in actives:
        if v is not None and a not in definition.legs[v].active_joints:
            continue
        b = codegen.Block("t")
        emit(f"_leg_jrow_a{a}{sfx}", SIG_LEG_B, b, full_frame.leg_jacobian_row_block(b, st, frame, lp, k_inv, a),
             leg_index=v, c_signature=C_SIG_LEG_B.format(f"_leg_jrow_a{a}{sfx}"))
    b = codegen.Block("t")
    mass, cor, grav = full_frame.leg_terms_block(b, st, leg, frame, lp, k_inv)
    emit(f"_leg_terms{sfx}", SIG_LEG_B, b, [x for row in mass.tolist() for x in row] + cor + grav, leg_index=v,
         c_signature=C_SIG_LEG_B.format(f"_leg_terms{sfx}"))
    b = codegen.Block("t")
    y = full_frame.leg_regressor_block(b, st, leg, frame, lp, k_inv, link_params)
    emit(f"_leg_regressor{sfx}", SIG_LEG_B, b, [x for row in y for x in row], leg_index=v,
         c_signature=C_SIG_LEG_B.format(f"_leg_regressor{sfx}"))


def _write_atomically(target, source, info, c_source, provenance):
    """Write a private sibling folder, compile there, then move it in under the model-dir lock:
    never a half model, and a concurrent run that finished first with the same manifest wins."""
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.with_name(f".{target.name}.tmp-{os.getpid()}-{secrets.token_hex(4)}")
    tmp.mkdir()                 # mode 0o777 minus the umask (mkdtemp would force 0700)
    try:
        (tmp / MODULE_FILE).write_text(source)
        (tmp / csource.C_FILE).write_text(c_source)
        t0 = time.perf_counter()
        info["c_library"] = csource.compile_library(tmp)
        provenance["compile_seconds"] = round(time.perf_counter() - t0, 3)
        info = seal(info)
        (tmp / PROVENANCE_FILE).write_text(json.dumps(provenance, indent=2, sort_keys=True) + "\n")
        (tmp / MODEL_FILE).write_text(manifest_text(info))
        with _model_dir_lock(target.parent):
            _remove_abandoned(target)
            if _verified_manifest(target) == info["manifest_sha256"]:
                shutil.rmtree(tmp, ignore_errors=True)      # an equal model is already in place
                return
            if target.exists() or target.is_symlink():
                old = target.with_name(f".{target.name}.old-{os.getpid()}-{secrets.token_hex(4)}")
                os.rename(target, old)
                os.rename(tmp, target)
                shutil.rmtree(old, ignore_errors=True)
            else:
                os.rename(tmp, target)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


class _model_dir_lock:
    """An exclusive flock on the model dir itself (nothing left behind; released on any exit,
    also when the process is killed)."""

    def __init__(self, folder):
        self.folder = folder

    def __enter__(self):
        self.fd = os.open(self.folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
        fcntl.flock(self.fd, fcntl.LOCK_EX)
        return self

    def __exit__(self, *exc):
        fcntl.flock(self.fd, fcntl.LOCK_UN)
        os.close(self.fd)


def _verified_manifest(target):
    """manifest_sha256 of the artifact at ``target`` if it verifies (manifest and module), else None."""
    try:
        info = read_manifest(target)
        module = read_verified(target, info["module"], 1 << 28, "")
    except ArtifactError:
        return None
    return info["manifest_sha256"] if hashlib.sha256(module).hexdigest() == info["module_sha256"] else None


def _remove_abandoned(target):
    """Temporary folders of runs that died (SIGKILL, power loss): their pid no longer runs."""
    for p in target.parent.glob(f".{target.name}.*-*-*"):
        pid = p.name[len(target.name) + 2:].split("-")[1] if p.name.count("-") >= 2 else ""
        if pid.isdigit() and not _alive(int(pid)):
            shutil.rmtree(p, ignore_errors=True)


def _alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True
