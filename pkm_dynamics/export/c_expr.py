"""Definition expressions (the safe parser's trees, :mod:`pkm_dynamics.definition.expressions`) as C code.

Only the parsed tree is translated, node by node (numbers, ``pi``, named constants, ``+ - * / **``,
the whitelisted functions); no text of the definition reaches the C file except through it, and
nothing is evaluated. A named constant becomes ``<constants>.<name>`` (a struct member).
"""

import math

# C keywords and names of <math.h> a constant must not shadow as a struct member
_RESERVED = frozenset("""auto break case char const continue default do double else enum extern float for goto if
inline int long register restrict return short signed sizeof static struct switch typedef union unsigned void
volatile while _Bool _Complex _Imaginary bool class new delete this template typename namespace operator""".split())


def c_identifier(name):
    """The struct member name of a definition constant (a Python identifier; C keywords get '_')."""
    return name + "_" if name in _RESERVED else name


def c_number(value):
    """A double literal that round-trips exactly (Python's shortest repr is valid C)."""
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"non-finite number {value!r} has no C literal")
    text = repr(value)
    return text if any(c in text for c in ".e") else text + ".0"


def expr_to_c(expr, constants="c"):
    """C text of a parsed :class:`~pkm_dynamics.definition.expressions.Expr`; ``constants`` is the struct."""
    return _node(expr.node, constants)


def _node(node, k):
    kind = node[0]
    if kind == "num":
        return c_number(node[1])
    if kind == "pi":
        return c_number(math.pi)
    if kind == "name":
        return f"{k}->{c_identifier(node[1])}"
    if kind == "neg":
        return f"(-{_node(node[1], k)})"
    if kind == "call":
        return f"{node[1]}(" + ", ".join(_node(a, k) for a in node[2:]) + ")"
    a, b = _node(node[1], k), _node(node[2], k)
    if kind == "**":
        return f"pow({a}, {b})"
    if kind in ("+", "-", "*", "/"):
        return f"({a} {kind} {b})"
    raise ValueError(f"unknown expression node {kind!r}")
