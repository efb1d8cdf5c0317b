"""Exports write into --out and nowhere else: a symbolic link planted in the output folder (a file
of the export, or one of its subfolders, pointing outside) is refused and the target outside is left
as it was; an existing hard link is replaced, not written through; an empty --out is refused (it
would be the current folder). Every --lang goes through the one writer (export/output.py)."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from pkm_dynamics.export import LANGUAGES, ExportError, export
from pkm_dynamics.export.output import write_files

REPO = Path(__file__).resolve().parent.parent
ROBOT = "3RRR"
# one file of each language's export (c: in a subfolder; matlab and mjcf: at the top)
PLANTED = {"c": "include/pkm_3RRR.h", "matlab": "pkm_3RRR_inverse_dynamics.m", "mjcf": "3RRR.xml"}


def _langs():
    out = []
    for lang in LANGUAGES:
        marks = []
        if lang == "mjcf":
            try:
                import mujoco  # noqa: F401
            except ImportError:
                marks.append(pytest.mark.skip(reason="mjcf export needs MuJoCo"))
        out.append(pytest.param(lang, marks=marks))
    return out


@pytest.mark.parametrize("lang", _langs())
def test_a_planted_file_link_is_refused_and_its_target_untouched(lang, tmp_path):
    outside = tmp_path / "outside.txt"
    outside.write_text("not the export's\n")
    out = tmp_path / "out"
    (out / PLANTED[lang]).parent.mkdir(parents=True, exist_ok=True)
    os.symlink(outside, out / PLANTED[lang])
    with pytest.raises(ExportError, match="is a symbolic link; an export never writes through a link"):
        export(ROBOT, lang, out)
    assert outside.read_text() == "not the export's\n" and (out / PLANTED[lang]).is_symlink()


def test_a_planted_subfolder_link_is_refused(tmp_path):
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    out = tmp_path / "out"
    out.mkdir()
    os.symlink(elsewhere, out / "include")
    with pytest.raises(ExportError, match="include is a symbolic link"):
        export(ROBOT, "c", out)
    assert list(elsewhere.iterdir()) == []


def test_a_hard_link_is_replaced_not_written_through(tmp_path):
    outside = tmp_path / "outside.h"
    outside.write_text("kept\n")
    out = tmp_path / "out"
    (out / "include").mkdir(parents=True)
    os.link(outside, out / PLANTED["c"])
    export(ROBOT, "c", out)
    assert outside.read_text() == "kept\n"
    assert (out / PLANTED["c"]).read_text().startswith("/*") and not (out / PLANTED["c"]).samefile(outside)
    assert not [p for p in out.rglob(".*.tmp")]                 # no temporary file left


def test_out_may_itself_be_a_link_to_a_folder(tmp_path):
    real = tmp_path / "real"
    real.mkdir()
    os.symlink(real, tmp_path / "named")
    export(ROBOT, "matlab", tmp_path / "named")
    assert (real / PLANTED["matlab"]).is_file()


@pytest.mark.parametrize("lang", LANGUAGES)
@pytest.mark.parametrize("out", ["", "   "])
def test_an_empty_out_is_refused(lang, out, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ExportError, match="--out is empty"):
        export(ROBOT, lang, out)
    assert list(tmp_path.iterdir()) == []


def test_the_writer_refuses_paths_that_leave_the_folder(tmp_path):
    for rel in ("../x", "/etc/x", "a/../../x", ""):
        with pytest.raises(ExportError, match="not a plain relative path"):
            write_files(tmp_path, {rel: "x"})
    (tmp_path / "f").write_text("a file")
    with pytest.raises(ExportError, match="not a folder"):
        write_files(tmp_path / "f", {"x": "x"})


def test_cli_empty_out_and_planted_link_are_one_line_exit_2(tmp_path):
    outside = tmp_path / "outside.txt"
    outside.write_text("kept\n")
    out = tmp_path / "out"
    (out / "include").mkdir(parents=True)
    os.symlink(outside, out / PLANTED["c"])
    for args in (["--out", ""], ["--out", str(out)]):
        r = subprocess.run([sys.executable, "-m", "pkm_dynamics", "export", ROBOT, "--lang", "c", *args],
                           capture_output=True, text=True, timeout=300, cwd=tmp_path)
        lines = r.stderr.splitlines()
        assert r.returncode == 2 and len(lines) == 1 and lines[0].startswith("pkm-dynamics: export: "), r.stderr
    assert outside.read_text() == "kept\n" and sorted(p.name for p in tmp_path.iterdir()) == ["out", "outside.txt"]
