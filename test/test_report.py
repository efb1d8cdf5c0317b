"""`pkm-dynamics report`: every method × parameter form is counted, beside the numbers of Job 2018."""

from pathlib import Path

from pkm_dynamics.definition.load import load_definition
from pkm_dynamics.generator.job2018 import METHODS, TABLE_FILE, method_labels, table_5_7
from pkm_dynamics.generator.report import build_report

REPO = Path(__file__).resolve().parent.parent


def test_report_rows_for_one_robot():
    text = build_report(["3RPR"])
    for method in ("abdellatif", "constraint", "newton_euler"):
        for form in (1, 2, 3):
            assert f"| {method} | DynPar {form} |" in text
    job2018 = table_5_7()["3RPR"]
    for method, (label, form) in method_labels().items():
        assert f"| Job 2018: {label} | DynPar {form} | {job2018.tau[method]} |" in text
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


def test_table_5_7_lives_in_one_data_file():
    """The five robots with all three methods, and no copy of the numbers in the code that uses them."""
    table = table_5_7()
    assert sorted(table) == ["3RPR", "3RRR", "4PRRR", "6UPS", "delta"]
    assert all(set(row.tau) == set(METHODS) for row in table.values())
    assert table["6UPS"].jacobian == {"opensymoro": 6770, "abdellatif": 1060, "paradyn": 1097}   # the thesis's row
    assert TABLE_FILE.is_file() and TABLE_FILE.parent.name == "data"
    sources = list((REPO / "pkm_dynamics").rglob("*.py")) + list((REPO / "bench").glob("*.py"))
    for path in sources:
        text = path.read_text()
        assert not ("4476" in text and "5229" in text), f"{path}: a copy of Table 5.7"


def test_report_of_a_robot_a_projection_does_not_take_has_a_row_for_it():
    """An asymmetric PKM (legs with their own chains): the report completes, the abdellatif row is
    counted, and each reference projection's row is either counted or says in one line, naming the
    robot and the method, that the projection does not take it (an ArtifactError of the method's
    generator, caught by the report; any other exception ends the report)."""
    robot = REPO / "test" / "robots" / "asymmetric" / "3RRR_PRR_RPR.yaml"
    name = load_definition(robot).name
    rows = {line.split(" | ")[0].lstrip("| "): line for line in build_report([str(robot)], forms=(2,)).splitlines()
            if line.startswith("| ") and "| DynPar 2 |" in line}
    assert sorted(rows) == ["abdellatif", "constraint", "newton_euler"], rows
    assert int(rows["abdellatif"].split(" | ")[2]) > 0
    for method in ("constraint", "newton_euler"):
        cells = rows[method].split(" | ")
        if "not supported: " in rows[method]:
            assert f"not supported: {name}: the {method} projection" in cells[4], rows[method]
        else:
            assert int(cells[2]) > 0 and int(cells[3]) > 0, rows[method]
