"""Straight-line code blocks -> common-subexpression-eliminated Python source, and op counts.

A :class:`Block` records staged assignments (``let``): intermediate results become symbols, so
the expression trees stay small (generation-notes.md: staging is what keeps SymPy fast). One
``sympy.cse`` over the whole block then recovers the remaining sharing, and the assignments are
emitted in dependency order; anything the outputs do not need is dropped.

The emitted code uses only ``+ - * /``, ``sin``/``cos``/``sqrt`` passed in as arguments, so the
same function evaluates Python floats (one state, fastest) or NumPy arrays (a batch).
"""

import ast
import math

import sympy as sp
from sympy.printing.str import StrPrinter

# Weights of the seed's Table 5.7: ± 1, × 1, / 4, sin/cos 10, assignment 1 (sqrt counted as 10).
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


_printer = _Printer({"order": "none"})


def to_code(expr):
    return _printer.doprint(expr)


def emit_function(name, signature, block, outputs, loads, calls=()):
    """Python source of ``def name(signature): ... return (outputs)``.

    ``loads`` maps input symbols to the code that reads them (e.g. ``X[3]``); only those used
    are emitted. ``calls`` are raw lines (sub-function calls) placed after the loads; the
    symbols they define may appear in ``block`` and ``outputs``.
    """
    exprs = [e for _, e in block.assignments] + list(outputs)
    replacements, reduced = sp.cse(exprs, symbols=sp.numbered_symbols("x"), order="none")
    defs = {s: e for s, e in replacements}
    n_assign = len(block.assignments)
    defs.update({s: e for (s, _), e in zip(block.assignments, reduced[:n_assign])})
    outs = reduced[n_assign:]

    emitted, order = set(), []

    def visit(sym):
        stack = [(sym, False)]
        while stack:
            s, done = stack.pop()
            if done:
                if s not in emitted:
                    emitted.add(s)
                    order.append(s)
                continue
            if s in emitted or s not in defs:
                continue
            stack.append((s, True))
            stack.extend((f, False) for f in defs[s].free_symbols if f in defs and f not in emitted)

    for o in outs:
        for f in sp.sympify(o).free_symbols:
            visit(f)
    used = set()
    for s in order:
        used |= defs[s].free_symbols
    for o in outs:
        used |= sp.sympify(o).free_symbols
    lines = [f"def {name}({signature}):"]
    lines += [f"    {s} = {loads[s]}" for s in sorted(used & set(loads), key=str)]
    lines += [f"    {c}" for c in calls]
    lines += [f"    {s} = {to_code(defs[s])}" for s in order]
    lines.append("    return (" + ", ".join(to_code(o) for o in outs) + ("," if len(outs) == 1 else "") + ")")
    return "\n".join(lines) + "\n"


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
                elif isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and not node.func.id.startswith("_"):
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
