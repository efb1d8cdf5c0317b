"""Definition -> generated NumPy/Python module + model.json, written atomically.

Pipeline (method.md): leg model once (leg_model.py) -> per-leg projection and platform dynamics
(projection.py) -> CSE'd straight-line code (codegen.py) -> artifact folder.
"""

import datetime
import hashlib
import json
import os
import shutil
import tempfile
import time
from pathlib import Path

import sympy as sp

from .. import __version__
from ..artifact import MODULE_FILE, MODEL_FILE, artifact_dir
from ..parameters import leg_names, leg_offset, parameter_names, parameter_values
from . import codegen, csource, projection
from .leg_model import build_leg_model

_GENERIC_LEG = [n.replace("RA1_", "RA_").replace("pK1_", "pK_").replace("gA1_", "gA_") for n in leg_names(1)]
SIG_LEG = "sin, cos, sqrt, q, X, P, o"
SIG_TOP = "sin, cos, sqrt, X, Q, P"
C_SIG_IK = "static void leg_ik(const double *q, const double *P, double *out)"
C_SIG_LEG = "static void {}(const double *q, const double *X, const double *P, int o, double *out)"
C_SIG_TOP = "static void {}(const double *X, const double *Q, const double *P, double *out)"


def generate_model(definition, model_dir=None, fold_values=False, values=None):
    """Generate the model of ``definition``; returns the artifact folder (a Path)."""
    t0 = time.perf_counter()
    values = values or definition.values()
    names = parameter_names(definition)
    numbers = parameter_values(definition, values)
    source, c_source, counts = build_source(definition, names, numbers if fold_values else None)
    seconds = time.perf_counter() - t0
    target = artifact_dir(definition, model_dir, values.sha256() if fold_values else None)
    info = {
        "robot": definition.name,
        "description": definition.description,
        "structure_sha256": definition.structure_sha256(),
        "values_sha256": values.sha256(),
        "folded_values": bool(fold_values),
        "generator_version": __version__,
        "sympy_version": sp.__version__,
        "created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "generation_seconds": round(seconds, 3),
        "dof": definition.dof,
        "platform_dof": list(definition.platform_dof),
        "n_legs": len(definition.legs),
        "n_leg_joints": definition.n_leg_joints,
        "active_joints": [leg.active_joint for leg in definition.legs],
        "actuator_names": definition.actuator_names,
        "actuator_types": [definition.chain[leg.active_joint - 1].type for leg in definition.legs],
        "parameters": names,
        "module": MODULE_FILE,
        "module_sha256": hashlib.sha256(source.encode()).hexdigest(),
        "operation_counts": {
            "platform_wrench": counts["platform_wrench"]["weighted"],
            "inverse_jacobian": counts["inverse_jacobian"]["weighted"],
            "dynamics_terms": counts["dynamics_terms"]["weighted"],
            "leg_ik": counts["leg_ik"]["weighted"],
            "weights": "+- 1, * 1, / 4, sin/cos/sqrt 10, assignment 1 (seed Table 5.7)",
            "per_function": {k: {kk: vv for kk, vv in v.items() if kk != "calls"} | {"calls": v["calls"]}
                             for k, v in counts.items()},
        },
    }
    _write_atomically(target, source, info, c_source)
    return target


def build_source(definition, names, numbers=None):
    """Python source of the model and its op counts; ``numbers`` folds the values in."""
    index = {n: i for i, n in enumerate(names)}
    shared = {n: sp.Symbol(n) for n in names}
    generic_leg = {n: sp.Symbol(n) for n in _GENERIC_LEG}
    n_t = definition.n_leg_joints
    rows = []
    for i, j in enumerate(definition.chain[:definition.coupling_joint]):
        row = {"type": j.type}
        for k, e in j.mdh.items():
            row[k] = shared[f"c{i + 1}_{k}"] if not e.is_literal else e.to_sympy({})
        rows.append(row)

    def symbol(name):
        return generic_leg[name] if name.startswith(("gA_", "RA_", "pK_")) else shared[name]

    leg = build_leg_model(rows, n_t, symbol)
    st = projection.State(definition.platform_dof)
    n = definition.dof
    loads_shared = {s: f"P[{index[nm]}]" for nm, s in shared.items()}
    loads_leg = {s: f"P[o + {k}]" for k, s in enumerate(generic_leg.values())}
    loads_q = {s: f"q[{k}]" for k, s in enumerate(leg.q)}
    loads = {**st.loads, **loads_shared, **loads_leg, **loads_q}

    def lp(name):
        return generic_leg[name]

    def fold_map(leg_index=None):
        if numbers is None:
            return None
        m = {s: sp.Float(numbers[nm]) for nm, s in shared.items()}
        if leg_index is not None:
            for g, real in zip(generic_leg.values(), leg_names(leg_index + 1)):
                m[g] = sp.Float(numbers[real])
        return m

    py_parts, c_parts = [], []

    def emit(name, signature, block, outputs, calls=(), leg_index=None, c_signature=None):
        fm = fold_map(leg_index)
        if fm is not None:
            block.assignments = [(s, e.xreplace(fm)) for s, e in block.assignments]
            outputs = [sp.sympify(o).xreplace(fm) for o in outputs]
        py, c = codegen.emit_function(name, signature, block, outputs, loads, calls, c_signature, n_t)
        py_parts.append(py)
        c_parts.append(c)

    # leg functions: one generic leg (parameters at offset o), or one per leg when folded
    leg_variants = [None] if numbers is None else list(range(len(definition.legs)))
    actives = sorted({lg.active_joint for lg in definition.legs})
    emit("leg_ik", "sin, cos, sqrt, q, P", codegen.Block("k"), list(leg.coupling_point) + list(leg.jacobian),
         c_signature=C_SIG_IK)
    for v in leg_variants:
        sfx = "" if v is None else f"_{v + 1}"
        b = codegen.Block("t")
        wrench, qd, qdd = projection.leg_wrench_block(b, st, leg, lp)
        emit(f"_leg_wrench{sfx}", SIG_LEG, b, wrench + qd + qdd, leg_index=v,
             c_signature=C_SIG_LEG.format(f"_leg_wrench{sfx}"))
        for a in actives:
            if v is not None and definition.legs[v].active_joint != a:
                continue
            b = codegen.Block("t")
            emit(f"_leg_jrow_a{a}{sfx}", SIG_LEG, b, projection.leg_jacobian_row_block(b, st, leg, lp, a),
                 leg_index=v, c_signature=C_SIG_LEG.format(f"_leg_jrow_a{a}{sfx}"))
        b = codegen.Block("t")
        mass, cor, grav = projection.leg_terms_block(b, st, leg, lp)
        emit(f"_leg_terms{sfx}", SIG_LEG, b, [x for row in mass.tolist() for x in row] + cor + grav,
             leg_index=v, c_signature=C_SIG_LEG.format(f"_leg_terms{sfx}"))

    def call(fn, i, outs):
        if numbers is None:
            return codegen.Call(fn, i, leg_offset(definition, i), outs)
        return codegen.Call(f"{fn}_{i + 1}", i, 0, outs)

    n_legs = len(definition.legs)
    # τ_s = τ_P + Σ J_s^{qj ᵀ} τ_j  (eq. 3.48)
    b = codegen.Block("p")
    plat = projection.platform_wrench_block(b, st, lambda s: shared[s])
    calls, wsum, qds, qdds = [], list(plat), [], []
    for i in range(n_legs):
        w = [f"w{i}_{k}" for k in range(n)]
        qd = [f"qd{i}_{k}" for k in range(n_t)]
        qdd = [f"qdd{i}_{k}" for k in range(n_t)]
        calls.append(call("_leg_wrench", i, w + qd + qdd))
        wsum = [acc + sp.Symbol(x) for acc, x in zip(wsum, w)]
        qds += [sp.Symbol(x) for x in qd]
        qdds += [sp.Symbol(x) for x in qdd]
    emit("platform_wrench", SIG_TOP, b, wsum + qds + qdds, calls, c_signature=C_SIG_TOP.format("platform_wrench"))

    # J_s^{qa}: active rows of every leg (eq. 3.45/3.46)
    b = codegen.Block("p")
    calls, rows_out = [], []
    for i, lg in enumerate(definition.legs):
        outs = [f"j{i}_{k}" for k in range(n)]
        calls.append(call(f"_leg_jrow_a{lg.active_joint}", i, outs))
        rows_out += [sp.Symbol(x) for x in outs]
    emit("inverse_jacobian", SIG_TOP, b, rows_out, calls, c_signature=C_SIG_TOP.format("inverse_jacobian"))

    # explicit M, c, g in quasi-coordinates (eq. 3.49–3.52)
    b = codegen.Block("p")
    mass, cor, grav = projection.platform_terms_block(b, st, lambda s: shared[s])
    m_acc = [x for row in mass for x in row]
    calls = []
    for i in range(n_legs):
        mo = [f"m{i}_{k}" for k in range(n * n)]
        co = [f"c{i}_{k}" for k in range(n)]
        go = [f"g{i}_{k}" for k in range(n)]
        calls.append(call("_leg_terms", i, mo + co + go))
        m_acc = [a + sp.Symbol(x) for a, x in zip(m_acc, mo)]
        cor = [a + sp.Symbol(x) for a, x in zip(cor, co)]
        grav = [a + sp.Symbol(x) for a, x in zip(grav, go)]
    emit("dynamics_terms", SIG_TOP, b, m_acc + cor + grav, calls, c_signature=C_SIG_TOP.format("dynamics_terms"))

    header = (f'"""Generated by pkm_dynamics {__version__} for robot {definition.name!r} '
              f"(structure {definition.structure_sha256()[:16]}). Do not edit.\n\n"
              "Functions take sin, cos, sqrt (math.* for one state, numpy.* for a batch), the state X\n"
              "(R row-major, v, w, a, dw in frame 0), the leg joints Q and the parameter vector P.\n"
              '"""\n\n')
    source = header + "\n\n".join(py_parts)
    c_source = csource.c_module(definition, c_parts)
    return source, c_source, codegen.count_operations(source)


def _write_atomically(target, source, info, c_source):
    """Write into a temporary sibling folder, compile there, then rename: never a half model."""
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.", dir=target.parent))
    try:
        (tmp / MODULE_FILE).write_text(source)
        (tmp / csource.C_FILE).write_text(c_source)
        t0 = time.perf_counter()
        info["c_library"] = csource.compile_library(tmp)
        info["c_library"]["compile_seconds"] = round(time.perf_counter() - t0, 3)
        (tmp / MODEL_FILE).write_text(json.dumps(info, indent=2) + "\n")
        if target.exists():
            old = target.with_name(f".{target.name}.old.{os.getpid()}")
            os.rename(target, old)
            os.rename(tmp, target)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.rename(tmp, target)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
