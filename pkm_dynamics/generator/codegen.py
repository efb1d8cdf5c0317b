"""Straight-line code blocks -> common-subexpression-eliminated Python source, and op counts.

A :class:`Block` records staged assignments (``let``): intermediate results become symbols, so
the expression trees stay small (docs/generation-notes.md: staging is what keeps SymPy fast). One
``sympy.cse`` over the whole block then recovers the remaining sharing, and the assignments are
emitted in dependency order; anything the outputs do not need is dropped.

The emitted code uses only ``+ - * /``, ``sin``/``cos``/``sqrt`` passed in as arguments, so the
same function evaluates Python floats (one state, fastest) or NumPy arrays (a batch).
"""

import ast
import math
import re

import sympy as sp
from sympy.printing.str import StrPrinter

# Weights of Table 5.7 of Job 2018: ± 1, × 1, / 4, sin/cos 10, assignment 1 (sqrt counted as 10).
OP_WEIGHTS = {"add": 1, "mul": 1, "div": 4, "func": 10, "assign": 1}


class Block:
    """Ordered assignments ``symbol = expression`` of one generated function."""

    def __init__(self, prefix):
        self.prefix = prefix
        self.assignments = []
        self._n = 0

    def let(self, expr):
        expr = sp.sympify(expr)
        if expr.is_Atom or (expr.is_Mul and len(expr.args) == 2 and expr.args[0] == -1 and expr.args[1].is_Atom):
            return expr
        sym = sp.Symbol(f"{self.prefix}{self._n}")
        self._n += 1
        self.assignments.append((sym, expr))
        return sym

    def let_matrix(self, m):
        return m.applyfunc(self.let)


class _Printer(StrPrinter):
    def _print_Pow(self, expr):
        b, e = expr.as_base_exp()
        base = self.parenthesize(b, 100)
        if e.is_Integer and 2 <= e <= 4:
            return "*".join([base] * int(e))
        if e.is_Integer and -4 <= e <= -1:
            return "1/(" + "*".join([base] * int(-e)) + ")"
        if e == sp.Rational(1, 2):
            return f"sqrt({self._print(b)})"
        if e == -sp.Rational(1, 2):
            return f"1/sqrt({self._print(b)})"
        return f"{base}**{self.parenthesize(e, 100)}"

    def _print_Rational(self, expr):
        return repr(float(expr))

    def _print_Integer(self, expr):
        return repr(float(expr))

    def _print_Float(self, expr):
        return repr(float(expr))

    def _print_Pi(self, expr):
        return repr(math.pi)


class _CPrinter(_Printer):
    def _print_Pow(self, expr):
        text = super()._print_Pow(expr)
        if "**" in text:
            b, e = expr.as_base_exp()
            return f"pow({self._print(b)}, {self._print(e)})"
        return text


_printer = _Printer({"order": "none"})
_c_printer = _CPrinter({"order": "none"})


def to_code(expr):
    return _printer.doprint(expr)


class Call:
    """A call of a generated leg function: ``outs = fn(leg i's joints, X, P, offset)``; with
    ``inverse`` also leg i's B⁻¹ (``B[i]``, after the joints) from the caller's IK."""

    def __init__(self, fn, leg, offset, outs, inverse=False):
        self.fn, self.leg, self.offset, self.outs, self.inverse = fn, leg, offset, list(outs), inverse


def lower(block, outputs):
    """CSE over the block and outputs; returns (ordered definitions, outputs, used symbols)."""
    # pulling common factors out of sums (m·a − m·g -> m·(a − g)) is cheap on staged expressions
    exprs = [sp.factor_terms(e) for _, e in block.assignments] + [sp.factor_terms(sp.sympify(o)) for o in outputs]
    replacements, reduced = sp.cse(exprs, symbols=sp.numbered_symbols("x"), order="none")
    defs = dict(replacements)
    n_assign = len(block.assignments)
    defs.update({s: e for (s, _), e in zip(block.assignments, reduced[:n_assign])})
    outs = [sp.sympify(o) for o in reduced[n_assign:]]
    # a definition that is only another symbol (or its negative) is an alias: substitute it
    # instead of assigning (the sign is absorbed by the products and sums that use it)

    def is_alias(e):
        return e.is_Symbol or (e.is_Mul and len(e.args) == 2 and e.args[0] == -1 and e.args[1].is_Symbol)

    alias = {s: e for s, e in defs.items() if is_alias(e)}
    for _ in range(len(alias)):
        resolved = {s: e.xreplace(alias) for s, e in alias.items()}
        if resolved == alias:
            break
        alias = resolved
    if alias:
        defs = {s: e.xreplace(alias) for s, e in defs.items() if s not in alias}
        outs = [o.xreplace(alias) for o in outs]

    # free_symbols is a set (its order follows the hash seed): visit in definition order so the
    # same definition always gives the same bytes
    rank = {s: k for k, s in enumerate(defs)}

    def in_order(symbols):
        return sorted(symbols, key=lambda s: (rank.get(s, -1), str(s)))

    emitted, order = set(), []
    for o in outs:
        stack = [(f, False) for f in in_order(o.free_symbols)]
        while stack:
            sym, done = stack.pop()
            if done:
                if sym not in emitted:
                    emitted.add(sym)
                    order.append(sym)
                continue
            if sym in emitted or sym not in defs:
                continue
            stack.append((sym, True))
            stack.extend((f, False) for f in in_order(defs[sym].free_symbols) if f in defs and f not in emitted)
    used = set()
    for sym in order:
        used |= defs[sym].free_symbols
    for o in outs:
        used |= o.free_symbols
    return [(sym, defs[sym]) for sym in order], outs, used


def emit_function(name, signature, block, outputs, loads, calls=(), c_signature=None, n_t=None, b_size=None):
    """(Python source, C source) of one straight-line function.

    ``loads`` maps input symbols to the code that reads them (``X[3]``, ``P[o + 2]``: the same
    text in both languages); only those used are emitted. ``calls`` (:class:`Call`) are leg
    function calls whose outputs the block and outputs may use. In C, leg i's joints start at
    ``Q + i·n_t`` and its B at ``B + i·b_size`` (default n_t², the B⁻¹ of a square leg Jacobian).
    """
    order, outs, used = lower(block, outputs)
    loaded = sorted(used & set(loads), key=str)
    py = [f"def {name}({signature}):"]
    py += [f"    {s} = {loads[s]}" for s in loaded]
    for c in calls:
        b = f"B[{c.leg}], " if c.inverse else ""
        py.append(f"    ({', '.join(c.outs)},) = {c.fn}(sin, cos, sqrt, Q[{c.leg}], {b}X, P, {c.offset})")
    py += [f"    {s} = {to_code(e)}" for s, e in order]
    py.append("    return (" + ", ".join(to_code(o) for o in outs) + ("," if len(outs) == 1 else "") + ")")
    cc = [f"    const double {s} = {loads[s]};" for s in loaded]
    for k, c in enumerate(calls):
        b = f"B + {c.leg * (n_t * n_t if b_size is None else b_size)}, " if c.inverse else ""
        cc.append(f"    double _r{k}[{len(c.outs)}];")
        cc.append(f"    {c.fn}(Q + {c.leg * n_t}, {b}X, P, {c.offset}, _r{k});")
        cc += [f"    const double {o} = _r{k}[{j}];" for j, o in enumerate(c.outs)]
    cc += [f"    const double {s} = {_c_printer.doprint(e)};" for s, e in order]
    cc += [f"    out[{k}] = {_c_printer.doprint(o)};" for k, o in enumerate(outs)]
    cc = [f"{c_signature} {{"] + _unused_parameters(c_signature, cc) + cc + ["}"]
    return "\n".join(py) + "\n", "\n".join(cc) + "\n"


def _unused_parameters(c_signature, body):
    """``(void)name;`` for each pointer parameter the body never reads (a row of J_s^qa from a given
    B⁻¹ needs no leg joints), so the export builds with -Wall -Wextra -Werror."""
    params = re.findall(r"\*\s*(\w+)\s*[,)]", c_signature)
    text = "\n".join(body)
    return [f"    (void){p};" for p in params if p != "out" and not re.search(rf"\b{p}\b", text)]


def count_operations(source):
    """Weighted operation count per function of generated source (one counter for every model)."""
    counts = {}
    for fn in ast.parse(source).body:
        if not isinstance(fn, ast.FunctionDef):
            continue
        c = {"add": 0, "mul": 0, "div": 0, "func": 0, "assign": 0, "calls": []}
        for stmt in fn.body:
            value = getattr(stmt, "value", None)
            if isinstance(stmt, ast.Assign) and _is_load(value):
                continue
            if isinstance(stmt, ast.Assign) and isinstance(value, ast.Call) and isinstance(value.func, ast.Name) \
                    and value.func.id.startswith("_"):
                c["calls"].append(value.func.id)
                continue
            if isinstance(stmt, ast.Assign):
                c["assign"] += 1
            for node in ast.walk(stmt):
                if isinstance(node, ast.BinOp):
                    c[{ast.Add: "add", ast.Sub: "add", ast.Mult: "mul", ast.Div: "div"}.get(type(node.op), "mul")] += 1
                elif isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
                    c["add"] += 1
                elif (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
                      and not node.func.id.startswith("_")):
                    c["func"] += 1
        c["own"] = sum(OP_WEIGHTS[k] * c[k] for k in OP_WEIGHTS)
        counts[fn.name] = c
    for name, c in counts.items():
        c["weighted"] = _total(name, counts)
    return counts


def _total(name, counts):
    c = counts[name]
    return c["own"] + sum(_total(sub, counts) for sub in c["calls"] if sub in counts)


def _is_load(value):
    """``x = X[3]`` / ``x = P[o + 2]``: reading an input, not an operation."""
    return isinstance(value, ast.Name) or (isinstance(value, ast.Subscript) and isinstance(value.value, ast.Name))
