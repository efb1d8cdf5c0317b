"""`pkm-dynamics report`: every method × parameter form is counted, beside the numbers of Job 2018."""

from pkm_dynamics.generator.report import build_report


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
