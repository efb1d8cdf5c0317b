"""Safe arithmetic expressions for definition files.

The text is parsed with :func:`ast.parse` (which never executes anything) and the tree is
checked against a whitelist: numbers, ``pi``, named constants, ``+ - * / **``, parentheses and
the functions ``sin cos tan asin acos atan atan2 sqrt``. Everything else is rejected with a
message. The accepted tree is converted into a tiny immutable form that can be evaluated with
``math`` or turned into a SymPy expression (SymPy is imported only for the latter).
"""

import ast
import math
import re

FUNCTIONS = {
    "sin": (1, math.sin), "cos": (1, math.cos), "tan": (1, math.tan),
    "asin": (1, math.asin), "acos": (1, math.acos), "atan": (1, math.atan),
    "atan2": (2, math.atan2), "sqrt": (1, math.sqrt),
}
_BINARY = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/", ast.Pow: "**"}
_MAX_LENGTH = 500
MAX_DEPTH = 60           # nesting depth of the parsed tree
MAX_EXPONENT = 100       # |exponent| of a constant-free exponent (10**10**10 must not hang SymPy)


class ExpressionError(ValueError):
    """The text is not an allowed expression; the message says why."""


class Expr:
    """A parsed expression: ``node`` is a nested tuple, ``names`` the constants it uses."""

    __slots__ = ("text", "node", "names")

    def __init__(self, text, node, names):
        self.text, self.node, self.names = text, node, frozenset(names)

    @property
    def is_literal(self):
        return not self.names

    def evaluate(self, constants):
        try:
            value = _evaluate(self.node, constants)
        except ExpressionError as exc:
            raise ExpressionError(f"cannot evaluate the expression: {exc}") from None
        if not math.isfinite(value):
            raise ExpressionError(f"the expression evaluates to {value}")
        return value

    def canonical(self):
        """A normalized text (for hashing): the parsed tree, independent of spacing."""
        return _canonical(self.node)

    def __repr__(self):
        return f"Expr({self.text!r})"


def parse(value, constants=()):
    """Parse a YAML scalar (int, float or str) into an :class:`Expr`.

    ``constants`` is the set of allowed names. Raises :class:`ExpressionError`, whose message
    never quotes the text (it may come from any file): it says what is wrong and at which column.
    """
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise ExpressionError(f"expected a number or an expression string, got {_what(value)}")
    if not isinstance(value, str):
        try:
            v = float(value)
        except OverflowError:
            raise ExpressionError("the number is too large") from None
        if not math.isfinite(v):
            raise ExpressionError(f"{v} is not a finite number")
        return Expr(repr(value), ("num", v), ())
    text = value.strip()
    if not text:
        raise ExpressionError("empty expression")
    if len(text) > _MAX_LENGTH:
        raise ExpressionError(f"expression longer than {_MAX_LENGTH} characters ({len(text)} characters)")
    lead = len(value) - len(value.lstrip())
    try:
        tree = ast.parse(text, mode="eval")
    except SyntaxError as exc:
        why = re.sub(r"'[^']{2,}'", "'...'", " ".join(str(exc.msg).split()))[:100]
        where = f" at column {exc.offset + lead}" if exc.offset else ""
        raise ExpressionError(f"the text is not a valid expression ({why}){where}") from None
    except (ValueError, RecursionError, MemoryError):
        raise ExpressionError("the text is not a valid expression") from None
    names = set()
    try:
        node = _convert(tree.body, lead, set(constants), names, 0)
    except RecursionError:
        raise ExpressionError("the expression is nested too deeply") from None
    expr = Expr(text, node, names)
    if not names:
        expr.evaluate({})     # a constant-free expression must be a finite number right away
    return expr


def _what(value):
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    return {list: "a list", dict: "a mapping", tuple: "a tuple"}.get(type(value), f"a {type(value).__name__}")


def _convert(n, lead, constants, names, depth):
    """The checked tree of ``n``; ``lead``: characters stripped before the text (for columns)."""
    at = f"at column {getattr(n, 'col_offset', 0) + lead + 1}"
    if depth > MAX_DEPTH:
        raise ExpressionError(f"the expression is nested too deeply (more than {MAX_DEPTH} levels)")
    depth += 1
    if isinstance(n, ast.Constant):
        if isinstance(n.value, bool) or not isinstance(n.value, (int, float)):
            raise ExpressionError(f"a {type(n.value).__name__} literal is not a number ({at})")
        try:
            v = float(n.value)
        except OverflowError:
            raise ExpressionError(f"number too large ({at})") from None
        if not math.isfinite(v):
            raise ExpressionError(f"{v} is not a finite number ({at})")
        return ("num", v)
    if isinstance(n, ast.Name):
        if n.id == "pi":
            return ("pi",)
        if n.id in constants:
            names.add(n.id)
            return ("name", n.id)
        known = ", ".join(sorted(constants))
        known = known if len(known) <= 120 else known[:117] + "..."
        raise ExpressionError(f"unknown name {at} (not pi or a constant; constants: {known or 'none'})")
    if isinstance(n, ast.UnaryOp) and isinstance(n.op, (ast.USub, ast.UAdd)):
        inner = _convert(n.operand, lead, constants, names, depth)
        return ("neg", inner) if isinstance(n.op, ast.USub) else inner
    if isinstance(n, ast.BinOp) and type(n.op) in _BINARY:
        left = _convert(n.left, lead, constants, names, depth)
        sub_names = set()
        right = _convert(n.right, lead, constants, sub_names, depth)
        names |= sub_names
        if isinstance(n.op, ast.Pow) and not sub_names:
            e = _evaluate(right, {})
            if not abs(e) <= MAX_EXPONENT:
                raise ExpressionError(f"exponent {e:.6g} is too large (at most {MAX_EXPONENT} in magnitude; {at})")
        return (_BINARY[type(n.op)], left, right)
    if isinstance(n, ast.Call):
        if not isinstance(n.func, ast.Name) or n.func.id not in FUNCTIONS:
            raise ExpressionError(f"a call of a function that is not allowed {at} (allowed: {', '.join(FUNCTIONS)})")
        if n.keywords:
            raise ExpressionError(f"keyword arguments are not allowed ({at})")
        if any(isinstance(a, ast.Starred) for a in n.args):
            raise ExpressionError(f"starred arguments are not allowed ({at})")
        arity = FUNCTIONS[n.func.id][0]
        if len(n.args) != arity:
            raise ExpressionError(f"'{n.func.id}' takes {arity} argument(s), got {len(n.args)} ({at})")
        return ("call", n.func.id) + tuple(_convert(a, lead, constants, names, depth) for a in n.args)
    raise ExpressionError(f"{_describe(n)} is not allowed {at} (only numbers, constants, pi, + - * / **, "
                          f"parentheses and {', '.join(FUNCTIONS)})")


_KINDS = {ast.Attribute: "attribute access", ast.Subscript: "subscript", ast.Lambda: "lambda",
          ast.ListComp: "comprehension", ast.SetComp: "comprehension", ast.DictComp: "comprehension",
          ast.GeneratorExp: "comprehension", ast.Compare: "comparison", ast.BoolOp: "boolean operator",
          ast.IfExp: "conditional", ast.NamedExpr: "assignment", ast.JoinedStr: "f-string",
          ast.List: "list", ast.Tuple: "tuple", ast.Dict: "dict", ast.Set: "set", ast.Starred: "starred"}


def _describe(n):
    if isinstance(n, ast.BinOp):
        return f"operator {type(n.op).__name__}"
    if isinstance(n, ast.UnaryOp):
        return f"unary operator {type(n.op).__name__}"
    return _KINDS.get(type(n), "construct")


def _evaluate(node, constants):
    kind = node[0]
    if kind == "num":
        return node[1]
    if kind == "pi":
        return math.pi
    if kind == "name":
        if node[1] not in constants:
            raise ExpressionError(f"no value for constant '{node[1]}'")
        return float(constants[node[1]])
    if kind == "neg":
        return -_evaluate(node[1], constants)
    if kind == "call":
        args = [_evaluate(a, constants) for a in node[2:]]
        try:
            return FUNCTIONS[node[1]][1](*args)
        except (ValueError, OverflowError) as exc:
            raise ExpressionError(f"{node[1]}({', '.join(f'{a:.6g}' for a in args)}): {exc}") from None
    a, b = _evaluate(node[1], constants), _evaluate(node[2], constants)
    try:
        if kind == "+":
            return a + b
        if kind == "-":
            return a - b
        if kind == "*":
            return a * b
        if kind == "/":
            return a / b
        return float(a ** b)
    except (ZeroDivisionError, OverflowError, TypeError) as exc:
        raise ExpressionError(f"{a:.6g} {kind} {b:.6g}: {exc}") from None


def _canonical(node):
    kind = node[0]
    if kind == "num":
        return repr(node[1])
    if kind in ("pi", "name"):
        return node[-1] if kind == "name" else "pi"
    if kind == "neg":
        return f"(-{_canonical(node[1])})"
    if kind == "call":
        return f"{node[1]}(" + ",".join(_canonical(a) for a in node[2:]) + ")"
    return f"({_canonical(node[1])}{kind}{_canonical(node[2])})"
