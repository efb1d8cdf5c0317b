"""Benchmark numbers come from the benchmarks: docs/benchmarks.md is written by them (bench/benchmarks_doc.py),
each section with its date, commit and machine, and the README links there instead of copying tables."""

import re
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / "bench"))

from benchmarks_doc import Run  # noqa: E402

# A measured cell: a number with a time or rate unit, or a speed ratio ("6.8×").
MEASURED = re.compile(r"^\s*~?[0-9][0-9.,]*\s*(µs|us|ms|ns|k/s|M/s|/s|×)(\s|$|\W)")
SECTION = re.compile(r"<!-- bench:([\w-]+):begin -->(.*?)<!-- bench:\1:end -->", re.S)
STAMP = re.compile(r"Run \d{4}-\d\d-\d\d \d\d:\d\d UTC, commit `[0-9a-f]{7,40}(\+dirty)?`, machine: \d+ CPUs "
                   r"\(.+\), Python [\d.]+, load average \(1/5/15 min\) [\d.]+ / [\d.]+ / [\d.]+ at start")


def measured_table_rows(text):
    """Table rows of a Markdown text that hold a measured time, rate or speed ratio."""
    rows = []
    for line in text.splitlines():
        if line.startswith("|") and any(MEASURED.match(cell) for cell in line.strip("|").split("|")):
            rows.append(line)
    return rows


def test_readme_has_no_benchmark_table_and_links_the_written_one():
    text = (REPO / "README.md").read_text()
    assert measured_table_rows(text) == []
    assert "(docs/benchmarks.md)" in text


def test_the_detector_finds_a_copied_table():
    copied = "| robot | C library |\n|---|---|\n| 6UPS | 1.83 µs |\n| 3RRR | 577 k/s |\n| x | 6.8× |\n"
    assert len(measured_table_rows(copied)) == 3


def test_every_benchmark_section_carries_date_commit_and_load():
    sections = dict(SECTION.findall((REPO / "docs" / "benchmarks.md").read_text()))
    assert {"core", "c"} <= set(sections)
    for name, body in sections.items():
        assert STAMP.search(body), f"section {name} has no run stamp"
        assert measured_table_rows(body) or "```text" in body, f"section {name} holds no measurement"


def test_a_section_is_replaced_and_the_others_kept(tmp_path):
    doc = tmp_path / "benchmarks.md"
    run = Run()
    run.write(doc, "one", "First", "python bench/a.py", "| a | 1 µs |")
    run.write(doc, "two", "Second", "python bench/b.py", "| b | 2 µs |")
    run.write(doc, "one", "First", "python bench/a.py --more", "| a | 3 µs |")
    text = doc.read_text()
    sections = dict(SECTION.findall(text))
    assert list(sections) == ["one", "two"]
    assert "3 µs" in sections["one"] and "1 µs" not in text and "2 µs" in sections["two"]
    assert all(STAMP.search(body) for body in sections.values())


def test_bench_core_writes_the_artifacts_own_counts(tmp_path, models):
    """A tiny bench_core run writes its section with the operation counts of the current artifact
    and a real compile time (read from provenance.json), not numbers from an older model."""
    import subprocess

    doc = tmp_path / "benchmarks.md"
    out = subprocess.run([sys.executable, str(REPO / "bench" / "bench_core.py"), "--robots", "3RRR", "--repeat", "20",
                          "--batch", "50", "--doc", str(doc)], capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-2000:]
    section = dict(SECTION.findall(doc.read_text()))["core"]
    assert STAMP.search(section)
    row = [line for line in section.splitlines() if line.startswith("| 3RRR |")]
    cells = [c.strip() for c in row[0].strip("|").split("|")]
    ops = models["3RRR"].info["operation_counts"]
    assert cells[3:5] == [str(ops["platform_wrench"]), str(ops["inverse_jacobian"])]
    assert float(cells[2]) > 0                       # the compile seconds, never nan
