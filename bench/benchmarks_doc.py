"""Sections of docs/benchmarks.md, each written by the benchmark that measured it.

Every benchmark called with ``--doc docs/benchmarks.md`` (as ``make bench`` does) replaces its
own section, between ``<!-- bench:NAME:begin -->`` and ``<!-- bench:NAME:end -->``, and leaves
the others as they are. A benchmark without a table of its own is run through this file, which
puts its printed output into its section verbatim:

    python bench/benchmarks_doc.py --doc docs/benchmarks.md --section runtime \
        --title "..." --command "python bench/bench_runtime.py --states 500" [--command ...]
 A section starts with the date, the commit and the machine (CPU count,
CPU model, load average at start and end of the run): the machine may be shared, and a number
means little without its load.
"""

import argparse
import datetime
import os
import platform
import re
import shlex
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
HEADER = """# Benchmarks

Written by the benchmarks themselves (`make bench`, or one script with `--doc docs/benchmarks.md`);
do not edit by hand. Each section carries the date, commit and machine of its own run. Medians,
and ratios measured in the same run, are the figures to compare; absolute times depend on the
load shown.
"""


def commit():
    """Short commit of the repository, with ``+dirty`` when tracked files other than
    docs/benchmarks.md (which the benchmarks themselves write) have changes."""
    def git(*args):
        return subprocess.run(["git", "-C", str(REPO), *args], capture_output=True, text=True,
                              timeout=30).stdout.strip()
    try:
        sha = git("rev-parse", "--short=12", "HEAD") or "unknown"
        changed = git("status", "--porcelain", "--untracked-files=no", "--", ".", ":(exclude)docs/benchmarks.md")
        return sha + ("+dirty" if changed else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def cpu_model():
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def load_average():
    return " / ".join(f"{x:.2f}" for x in os.getloadavg())


class Run:
    """Records the machine state when a benchmark starts; :meth:`write` adds the end state."""

    def __init__(self):
        self.started = datetime.datetime.now(datetime.timezone.utc)
        self.load_start = load_average()

    def machine_line(self):
        return (f"Run {self.started:%Y-%m-%d %H:%M} UTC, commit `{commit()}`, machine: "
                f"{os.cpu_count()} CPUs ({cpu_model()}), Python {platform.python_version()}, "
                f"load average (1/5/15 min) {self.load_start} at start, {load_average()} at end.")

    def write(self, path, name, title, command, body):
        """Replace section ``name`` of the Markdown file ``path`` (created if missing)."""
        path = Path(path)
        text = path.read_text() if path.exists() else HEADER
        begin, end = f"<!-- bench:{name}:begin -->", f"<!-- bench:{name}:end -->"
        section = "\n".join([begin, f"## {title}", "", self.machine_line(), "", f"`{command}`", "",
                             body.strip(), end])
        pattern = re.compile(re.escape(begin) + ".*?" + re.escape(end), re.S)
        if pattern.search(text):
            text = pattern.sub(lambda _: section, text)
        else:
            text = text.rstrip("\n") + "\n\n" + section + "\n"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
        print(f"wrote section '{name}' of {path}")


def table(header, rows):
    """A Markdown table from a header tuple and rows of already formatted cells."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)


def run_commands(commands):
    """Run each command (``python`` = this interpreter), echo and collect its output; stop at a failure."""
    blocks = []
    for command in commands:
        argv = shlex.split(command)
        if argv and argv[0] == "python":
            argv[0] = sys.executable
        print(f"$ {command}", flush=True)
        proc = subprocess.run(argv, cwd=REPO, capture_output=True, text=True)
        sys.stdout.write(proc.stdout)
        sys.stderr.write(proc.stderr)
        if proc.returncode != 0:
            raise SystemExit(f"{command}: exit code {proc.returncode}; the section is not written")
        blocks.append(f"$ {command}\n{proc.stdout.rstrip()}")
    return blocks


def main():
    ap = argparse.ArgumentParser(description="run benchmarks and put their output into one section")
    ap.add_argument("--doc", type=Path, required=True)
    ap.add_argument("--section", required=True)
    ap.add_argument("--title", required=True)
    ap.add_argument("--command", action="append", required=True, help="a benchmark command line (repeatable)")
    args = ap.parse_args()
    run = Run()
    blocks = run_commands(args.command)
    body = "Printed output of the run:\n\n```text\n" + "\n\n".join(blocks) + "\n```"
    run.write(args.doc, args.section, args.title, "; ".join(args.command), body)


if __name__ == "__main__":
    main()
