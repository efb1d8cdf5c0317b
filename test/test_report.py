"""`pkm-dynamics report`: every method × parameter form is counted, beside the numbers of Job 2018."""

from pkm_dynamics.report import build_report


def test_report_rows_for_one_robot():
    text = build_report(["3RPR"])
    for method in ("abdellatif", "constraint", "newton_euler"):
        for form in (1, 2, 3):
            assert f"| {method} | DynPar {form} |" in text
    assert "| Job 2018: ParaDyn | DynPar 3 | 684 |" in text
    goal = [line for line in text.splitlines() if line.startswith("| 3RPR |")]
    assert goal and "| yes |" in goal[0], goal
    # the counter's weights are stated, so the numbers can be reproduced
    assert "± 1, × 1, / 4, sin/cos 10" in text


# Counted by hand with the weights of Job 2018, Table 5.7: ± 1 (also unary minus), × 1, / 4,
# sin/cos/sqrt 10, assignment 1; reading an input (X[0], P[2]) is no operation.
HAND_COUNTED = '''
def _leg(sin, cos, sqrt, X, P):
    x0 = X[0]
    x1 = X[1]
    p = P[2]
    a = x0 + x1
    b = a*x0 - p
    c = -b/4.0
    d = sin(a)*cos(b)
    e = sqrt(c*c + 1.0)
    return (d + e, a)


def wrench(sin, cos, sqrt, X, P):
    r = _leg(sin, cos, sqrt, X, P)
    s = r*2.0
    return s
'''
# _leg:  x0, x1, p: loads, 0
#        a = x0 + x1         add 1, assign 1                      ->  2
#        b = a*x0 - p        mul 1, add 1, assign 1               ->  3
#        c = -b/4.0          add 1 (unary minus), div 4, assign 1 ->  6
#        d = sin(a)*cos(b)   func 2 × 10, mul 1, assign 1         -> 22
#        e = sqrt(c*c + 1.0) func 10, mul 1, add 1, assign 1      -> 13
#        return (d + e, a)   add 1 (a return is no assignment)    ->  1
#        total 47: add 5, mul 3, div 1, func 3, assign 5
# wrench: the call of the generated helper _leg adds its 47 (the call itself is no operation);
#        s = r*2.0           mul 1, assign 1                      ->  2, own 2, with _leg 49


def test_count_operations_matches_a_hand_count():
    from pkm_dynamics.generator.codegen import count_operations

    counts = count_operations(HAND_COUNTED)
    leg = counts["_leg"]
    assert {k: leg[k] for k in ("add", "mul", "div", "func", "assign")} == \
        {"add": 5, "mul": 3, "div": 1, "func": 3, "assign": 5}
    assert leg["weighted"] == 47
    assert counts["wrench"]["calls"] == ["_leg"]
    assert counts["wrench"]["own"] == 2
    assert counts["wrench"]["weighted"] == 49
