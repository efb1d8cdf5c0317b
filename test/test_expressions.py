"""The safe expression parser of definition files (pkm_dynamics.definition.expressions)."""

import math
import re
import time
from pathlib import Path

import pytest

from pkm_dynamics.definition import expressions
from pkm_dynamics.definition.expressions import ExpressionError, parse

CONSTS = {"l1": 0.4, "l2": 0.35, "rb": 0.6}


@pytest.mark.parametrize("text, expected", [
    ("l1", 0.4),
    ("2*pi/3", 2 * math.pi / 3),
    ("rb*cos(4*pi/3)", 0.6 * math.cos(4 * math.pi / 3)),
    ("-l1 + +l2", -0.05),
    ("l1**2 + sqrt(l2)", 0.16 + math.sqrt(0.35)),
    ("atan2(l1, -l2)", math.atan2(0.4, -0.35)),
    ("asin(0.5) + acos(0.5) + atan(1) + tan(0.3) + sin(l1)",
     math.asin(0.5) + math.acos(0.5) + math.atan(1) + math.tan(0.3) + math.sin(0.4)),
    ("(l1 - l2) / (l1 + l2)", 0.05 / 0.75),
    ("2**-3", 0.125),
    ("1e-3", 1e-3),
    ("  l1  ", 0.4),
])
def test_allowed_expressions_evaluate_like_math(text, expected):
    e = parse(text, CONSTS)
    assert e.evaluate(CONSTS) == pytest.approx(expected, rel=1e-15, abs=1e-15)


@pytest.mark.parametrize("value", [0, 3, -2.5, 1e-9])
def test_numbers_are_literals(value):
    e = parse(value)
    assert e.is_literal and e.evaluate({}) == value


@pytest.mark.parametrize("text, gist", [
    ("__import__('os').system('id')", "function that is not allowed at column 1"),
    ("open('/etc/passwd')", "function that is not allowed"),
    ("eval('1')", "function that is not allowed"),
    ("pi.real", "attribute access"),
    ("l1.__class__", "attribute access"),
    ("().__class__.__bases__[0]", "subscript"),
    ("l1[0]", "subscript"),
    ("lambda: 1", "lambda"),
    ("[x for x in (1, 2)]", "comprehension"),
    ("sum(x for x in (1, 2))", "function that is not allowed"),
    ("{x: 1 for x in (1,)}", "comprehension"),
    ("foo", "unknown name at column 1 (not pi or a constant; constants: l1, l2, rb)"),
    ("l1 * l3", "unknown name at column 6"),
    ("exp(1)", "function that is not allowed"),
    ("sin(1, 2)", "'sin' takes 1 argument(s), got 2"),
    ("atan2(1)", "'atan2' takes 2 argument(s), got 1"),
    ("sqrt()", "'sqrt' takes 1 argument(s), got 0"),
    ("sin(x=1)", "keyword arguments are not allowed"),
    ("sin(*l1)", "starred arguments are not allowed"),
    ("l1 if l2 else 0", "conditional"),
    ("l1 < l2", "comparison"),
    ("l1 and l2", "boolean operator"),
    ("(l1 := 2)", "assignment"),
    ("f'{l1}'", "f-string"),
    ("l1 // 2", "operator FloorDiv"),
    ("l1 % 2", "operator Mod"),
    ("l1 @ l2", "operator MatMult"),
    ("~1", "unary operator Invert"),
    ("not l1", "unary operator Not"),
    ("(1, 2)", "tuple"),
    ("[1]", "list"),
    ("'abc'", "is not a number"),
    ("True", "is not a number"),
    ("None", "is not a number"),
    ("1j", "is not a number"),
    ("1 +", "is not a valid expression"),
    ("import os", "is not a valid expression"),
    ("1; 2", "is not a valid expression"),
    ("1\x00", "is not a valid expression"),
    ("", "empty expression"),
    ("   ", "empty expression"),
    ("1e400", "is not a finite number"),
    ("9" * 400, "number too large"),
    ("1/0", "division by zero"),
    ("sqrt(-1)", "math domain error"),
    ("acos(2)", "math domain error"),
    ("(-8)**(1/3)", "cannot evaluate the expression"),
    ("1e200*1e200", "evaluates to inf"),
    ("l1 + " * 120 + "1", "longer than 500 characters"),
    ("-" * 200 + "1", "nested too deeply"),
    ("sin(" * 70 + "1" + ")" * 70, "nested too deeply"),
])
def test_rejected_expressions_say_what(text, gist):
    with pytest.raises(ExpressionError) as info:
        parse(text, CONSTS)
    msg = str(info.value)
    assert gist in msg
    assert "Traceback" not in msg and "\n" not in msg


@pytest.mark.parametrize("text", [
    "10**10**10", "10**(10**10)", "2**1000000", "(10**10)**(10**10)", "l1**(10**10)",
    "(1+1e-300)**(10**300)", "9**9**9**9", "2**2**2**2**2**2",
])
def test_huge_exponents_are_an_error_not_a_hang(text):
    t0 = time.perf_counter()
    with pytest.raises(ExpressionError) as info:
        parse(text, CONSTS)
    assert time.perf_counter() - t0 < 0.5
    assert "too large" in str(info.value) or "out of range" in str(info.value)


def test_moderate_exponents_and_symbolic_exponents_are_fine():
    assert parse("2**100").evaluate({}) == 2.0 ** 100
    assert parse("l1**-2", CONSTS).evaluate(CONSTS) == pytest.approx(0.4 ** -2)
    assert parse("2**l1", CONSTS).evaluate(CONSTS) == pytest.approx(2 ** 0.4)


def test_overflow_with_constants_is_reported_at_evaluation():
    e = parse("10**(l1*1000)", CONSTS)
    with pytest.raises(ExpressionError, match="out of range|inf"):
        e.evaluate(CONSTS)


@pytest.mark.parametrize("value", [True, None, [1], {"a": 1}, float("nan"), float("inf"), 10 ** 400])
def test_non_numbers_and_non_finite_yaml_scalars(value):
    with pytest.raises(ExpressionError):
        parse(value)


def test_parsing_never_executes_anything(tmp_path):
    marker = tmp_path / "pwned"
    for text in (f"__import__('os').system('touch {marker}')",
                 f"open('{marker}', 'w')",
                 f"[__import__('pathlib').Path('{marker}').touch() for _ in (1,)]"):
        with pytest.raises(ExpressionError):
            parse(text)
    assert not marker.exists()


def test_names_and_canonical_form():
    a = parse("rb * cos( 2*pi/3 )", CONSTS)
    b = parse("rb*cos(2*pi/3)", CONSTS)
    assert a.names == {"rb"} and not a.is_literal
    assert a.canonical() == b.canonical()
    assert parse("pi/2").is_literal
    assert parse("0").canonical() == parse("0.0").canonical()
    assert parse("l1 - l2", CONSTS).canonical() != parse("l2 - l1", CONSTS).canonical()


def test_to_sympy_agrees_with_numeric_evaluation():
    from pkm_dynamics.generator.sympy_expressions import expression_to_sympy

    sp = pytest.importorskip("sympy")
    syms = {k: sp.Symbol(k) for k in CONSTS}
    for text in ("rb*cos(4*pi/3) + l1**2", "atan2(l1, -l2) / sqrt(l2)", "-l1 + 1e-3", "2**-3 * asin(0.5)"):
        e = parse(text, CONSTS)
        value = float(expression_to_sympy(e, syms).subs({syms[k]: v for k, v in CONSTS.items()}))
        assert value == pytest.approx(e.evaluate(CONSTS), rel=1e-14)


def test_definition_code_never_uses_eval_or_sympify():
    pkg = Path(expressions.__file__).parent
    for name in ("expressions.py", "definition.py", "definition_reader.py"):
        src = (pkg / name).read_text()
        assert not re.search(r"(?<![\w.])(eval|exec|sympify|parse_expr|compile|__import__)\s*\(", src), name
        assert "yaml.load(" not in src and "unsafe_load" not in src and "FullLoader" not in src, name


def test_evaluating_without_a_constant_value_is_an_expression_error():
    with pytest.raises(ExpressionError, match="no value for constant 'l2'"):
        parse("l1 + l2", CONSTS).evaluate({"l1": 1.0})
