"""Definition expressions (the safe parser's trees, :mod:`pkm_dynamics.definition.expressions`) as
SymPy objects: translated node by node, never through ``sympify``. It lives in the generator,
the only stage that imports SymPy."""

import sympy as sp


def expression_to_sympy(expression, symbols):
    """SymPy form of a parsed :class:`~pkm_dynamics.definition.expressions.Expression`;
    ``symbols`` maps constant names to SymPy objects."""
    return _tree_to_sympy(expression.node, symbols)


def _tree_to_sympy(node, symbols):
    kind = node[0]
    if kind == "num":
        v = node[1]
        return sp.Integer(int(v)) if v.is_integer() else sp.Rational(repr(v))
    if kind == "pi":
        return sp.pi
    if kind == "name":
        return symbols[node[1]]
    if kind == "neg":
        return -_tree_to_sympy(node[1], symbols)
    if kind == "call":
        fn = getattr(sp, node[1])
        return fn(*[_tree_to_sympy(a, symbols) for a in node[2:]])
    a, b = _tree_to_sympy(node[1], symbols), _tree_to_sympy(node[2], symbols)
    return {"+": lambda: a + b, "-": lambda: a - b, "*": lambda: a * b,
            "/": lambda: a / b, "**": lambda: a ** b}[kind]()
