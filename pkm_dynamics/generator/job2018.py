"""Table 5.7 of Job 2018 (Studienarbeit, Leibniz Universität Hannover): the operation counts the
thesis reports for its five robots, the yardstick of ``pkm-dynamics report`` and bench/bench_core.py.

The numbers live in one data file, ``data/job2018_table_5_7.yaml`` (package data), with their
source and weights in its header.
"""

from dataclasses import dataclass
from pathlib import Path

import yaml

TABLE_FILE = Path(__file__).resolve().parent / "data" / "job2018_table_5_7.yaml"
METHODS = ("opensymoro", "abdellatif", "paradyn")


@dataclass(frozen=True)
class Table57Row:
    """One robot of Table 5.7: weighted ops of τ (and of the Jacobian J, where given) per method."""

    tau: dict
    jacobian: dict

    def best_tau(self):
        return min(self.tau.values())


def _counts(raw, robot, key):
    counts = raw.get(key) or {}
    if set(counts) - set(METHODS) or not all(isinstance(v, int) and v > 0 for v in counts.values()):
        raise ValueError(f"{TABLE_FILE.name}: robots.{robot}.{key} must map {', '.join(METHODS)} to counts")
    return dict(counts)


def method_labels():
    """{method key: (label, DynPar form)} in the thesis's column order."""
    raw = yaml.safe_load(TABLE_FILE.read_text(encoding="utf-8"))["methods"]
    return {m: (raw[m]["label"], raw[m]["parameters"]) for m in METHODS}


def table_5_7():
    """{robot name: Table57Row} as in the data file."""
    raw = yaml.safe_load(TABLE_FILE.read_text(encoding="utf-8"))
    return {robot: Table57Row(_counts(row, robot, "tau"), _counts(row, robot, "jacobian"))
            for robot, row in raw["robots"].items()}
