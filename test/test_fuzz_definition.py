"""Property-based fuzzing (hypothesis) of the definition reader and the expression parser.

Random text, random YAML structures and random mutations of a valid definition raise nothing but
DefinitionError (ExpressionError for the parser) with a bounded one-line message; valid inputs
(generated expressions with their value computed alongside, the shipped definition) succeed.
"""

import copy
import math
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pkm_dynamics.definition.load import definition_from_dict, load_definition_text
from pkm_dynamics.core.errors import MAX_DEFINITION_MESSAGE, DefinitionError
from pkm_dynamics.definition.expressions import ExpressionError, parse

REPO = Path(__file__).resolve().parent.parent
BASE_TEXT = (REPO / "config" / "robots" / "3RRR.yaml").read_text()
BASE = yaml.safe_load(BASE_TEXT)
FUZZ = settings(max_examples=30, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
KEYS = sorted(set(BASE) | {"mass", "com", "inertia", "type", "d", "theta", "base", "position", "euler",
                           "coupling", "active_joint", "ik_seed", "actuator_name", "<<"})

scalars = st.one_of(st.none(), st.booleans(), st.integers(-10 ** 40, 10 ** 40), st.floats(allow_nan=True),
                    st.text(max_size=30), st.sampled_from(["017", "1:30", "yes", "0x1F", "2001-13-45", "l1*2",
                                                           "__import__('os')", ".nan", "1e999", "pi/2"]))
trees = st.recursive(scalars, lambda inner: st.one_of(
    st.lists(inner, max_size=6), st.dictionaries(st.one_of(st.sampled_from(KEYS), st.text(max_size=8)), inner,
                                                 max_size=6)), max_leaves=20)


def only_definition_errors(call):
    try:
        return call()
    except DefinitionError as exc:
        msg = str(exc)
        assert len(msg) <= MAX_DEFINITION_MESSAGE and "\n" not in msg and msg.isprintable(), msg
        return None


@FUZZ
@given(st.text(max_size=400))
def test_random_text_gives_only_definition_errors(text):
    only_definition_errors(lambda: load_definition_text(text))


@FUZZ
@given(st.binary(max_size=300))
def test_random_bytes_give_only_definition_errors(data):
    only_definition_errors(lambda: load_definition_text(data))


@FUZZ
@given(trees)
def test_random_structures_as_yaml_and_as_dicts(tree):
    text = yaml.safe_dump(tree, allow_unicode=True)
    only_definition_errors(lambda: load_definition_text(text))
    only_definition_errors(lambda: definition_from_dict(tree))


def _paths(obj, prefix=()):
    yield prefix
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from _paths(v, prefix + (i,))


PATHS = [p for p in _paths(BASE) if p]


@FUZZ
@given(st.sampled_from(PATHS), trees)
def test_mutated_definition_gives_a_definition_or_a_definition_error(path, value):
    d = copy.deepcopy(BASE)
    target = d
    for k in path[:-1]:
        target = target[k]
    target[path[-1]] = value
    only_definition_errors(lambda: definition_from_dict(d))
    only_definition_errors(lambda: load_definition_text(yaml.safe_dump(d, allow_unicode=True)))


def test_the_unmutated_definition_loads():
    assert definition_from_dict(copy.deepcopy(BASE)).name == "3RRR"
    assert load_definition_text(BASE_TEXT).name == "3RRR"


# ------------------------------------------------------------------------------------ expressions
CONSTS = {"l1": 0.4, "l2": 0.35, "rb": 0.6}


@st.composite
def expressions(draw, depth=0):
    """(text, value): a valid expression and its value, computed alongside (never by eval)."""
    if depth > 4 or draw(st.integers(0, 3)) == 0:
        choice = draw(st.integers(0, 2))
        if choice == 0:
            v = draw(st.floats(0.01, 100, allow_nan=False))
            return repr(v), v
        if choice == 1:
            name = draw(st.sampled_from(sorted(CONSTS)))
            return name, CONSTS[name]
        return "pi", math.pi
    op = draw(st.sampled_from(["+", "-", "*", "/", "neg", "sin", "cos", "atan2", "sqrt"]))
    a, va = draw(expressions(depth + 1))
    if op == "neg":
        return f"-({a})", -va
    if op in ("sin", "cos"):
        return f"{op}({a})", getattr(math, op)(va)
    if op == "sqrt":
        return f"sqrt(({a})**2)", math.sqrt(va ** 2)
    b, vb = draw(expressions(depth + 1))
    if op == "atan2":
        return f"atan2({a}, {b})", math.atan2(va, vb)
    if op == "/":
        return (f"({a}) / ({b})", va / vb) if vb != 0 else (f"({a}) * ({b})", va * vb)
    return f"({a}) {op} ({b})", {"+": va + vb, "-": va - vb, "*": va * vb}[op]


@FUZZ
@given(expressions())
def test_valid_expressions_evaluate_to_their_value(case):
    text, value = case
    got = parse(text, CONSTS).evaluate(CONSTS)
    assert got == pytest.approx(value, rel=1e-12, abs=1e-12)


@FUZZ
@given(st.text(alphabet="0123456789.eE+-*/()_ ,:;'\"[]{}!@#$%^&|<>=~`?\\l1rbpisnqtcoaxj\x00\u00e9", max_size=60))
def test_random_expression_text_gives_only_expression_errors(text):
    try:
        v = parse(text, CONSTS).evaluate(CONSTS)
    except ExpressionError as exc:
        assert len(str(exc)) <= 300 and "\n" not in str(exc) and str(exc).isprintable(), str(exc)
    else:
        assert math.isfinite(v)
