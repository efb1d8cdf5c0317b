"""CLI command ``report`` (registered by cli/main.py): the operation-count comparison of every
robot × method × parameter form (:mod:`pkm_dynamics.generator.report`).

    pkm-dynamics report [--out docs/operation_counts.md] [--robots 3RRR 6UPS ...]
"""

from pathlib import Path

from pkm_dynamics.generator.report import ROBOTS


def cmd_report(args):
    from pkm_dynamics.generator.report import build_report   # SymPy: only for this command

    text = build_report(args.robots)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text + "\n")
    print(f"wrote {out}")
    return 0


def add_commands(sub, commands):
    p = sub.add_parser("report", help="write the operation-count comparison (docs/operation_counts.md)")
    p.add_argument("--out", default="docs/operation_counts.md")
    p.add_argument("--robots", nargs="+", default=ROBOTS)
    commands["report"] = cmd_report
