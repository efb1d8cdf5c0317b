"""The C evaluator and the exported project's fixed files are real C files, shipped as package data.

- pkm_dynamics/artifact/c/pkm_kernel.c and pkm_abi.c compile on their own as C99 with the
  artifact's compile flags and -Wall -Wextra -Werror -pedantic, for the layout of every robot in
  config/robots and of robots outside it;
- the artifact's model_functions.c and the export's source hold the kernel text of that file;
- `pip install .` (setup.py's build_py) copies the C files next to the modules, and the installed
  modules read them from there.
"""

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from pkm_dynamics.artifact import c_kernel
from pkm_dynamics.artifact.compiler import COMPILE_FLAGS
from pkm_dynamics.definition.load import load_definition, load_definition_text
from pkm_dynamics.export import c_text

REPO = Path(__file__).resolve().parent.parent
KERNEL_DIR = REPO / "pkm_dynamics" / "artifact" / "c"
EXPORT_DIR = REPO / "pkm_dynamics" / "export" / "c"
WARNINGS = ["-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror"]
ROBOTS = sorted(p.stem for p in (REPO / "config" / "robots").glob("*.yaml"))
EXPORT_TEMPLATES = ("pkm_X.h", "pkm_X.c", "pkm_X_eval.c", "CMakeLists.txt.in", "pkm_XConfig.cmake.in",
                    "README.md.in", "pkm_X_torsion.c")


def outside_definition():
    """A robot outside config/robots: the 3RRR actuated at its middle joint, no named constants used."""
    text = (REPO / "config" / "robots" / "3RRR.yaml").read_text()
    for old, new in (("name: 3RRR", "name: RRR_mid"), ("active_joint: 1", "active_joint: 2")):
        assert old in text, old
        text = text.replace(old, new)
    return load_definition_text(text)


def compile_alone(name, layout, tmp_path, extra=()):
    gcc = shutil.which("gcc")
    if not gcc:
        pytest.skip("no C compiler (gcc) on PATH")
    header = tmp_path / "layout.h"
    header.write_text(layout)
    cmd = [gcc, *COMPILE_FLAGS, *WARNINGS, *extra, "-include", str(header), str(KERNEL_DIR / name),
           "-o", str(tmp_path / (name + ".so")), "-lm"]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=300)


@pytest.mark.parametrize("name", ["pkm_kernel.c", "pkm_abi.c"])
@pytest.mark.parametrize("robot", ROBOTS + ["RRR_mid"])
def test_kernel_compiles_alone_without_warnings(name, robot, tmp_path):
    definition = outside_definition() if robot == "RRR_mid" else load_definition(
        REPO / "config" / "robots" / f"{robot}.yaml")
    proc = compile_alone(name, c_kernel.layout_defines(definition), tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]


FULL_FRAME = REPO / "test" / "robots" / "full_frame"


@pytest.mark.parametrize("robot", ["4RUU", "6RRRRRR"])
def test_frame_evaluator_compiles_alone_without_warnings(robot, tmp_path):
    """pkm_frame.c (full-frame legs) with the kernel it follows, for the layout of both full-frame
    test robots; other robots' evaluator text stays the kernel alone."""
    definition = load_definition(FULL_FRAME / f"{robot}.yaml")
    assert "#define NQ " in c_kernel.layout_defines(definition)
    proc = compile_alone("pkm_frame.c", c_kernel.layout_defines(definition), tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]
    text = c_kernel.kernel_text(definition)
    assert c_kernel.KERNEL in text and text.endswith(c_kernel.FRAME_KERNEL)
    plain = load_definition(REPO / "config" / "robots" / "6UPS.yaml")
    assert c_kernel.kernel_text(plain) == c_kernel.KERNEL and "NQ" not in c_kernel.layout_defines(plain)


ASYMMETRIC = REPO / "test" / "robots" / "asymmetric"


@pytest.mark.parametrize("robot", ["3RRR_PRR_RPR", "3UPS_3RUS"])
def test_asymmetric_evaluator_compiles_alone_without_warnings(robot, tmp_path):
    """pkm_asym.c (asymmetric PKMs) around the kernel, for the layout of both asymmetric test robots;
    a model's text is the kernel between the file's two parts, after the generated leg_ik dispatch."""
    definition = load_definition(ASYMMETRIC / f"{robot}.yaml")
    layout = c_kernel.layout_defines(definition)
    assert "LEG_JTYPE" in layout and "JTYPE[" not in layout.replace("LEG_JTYPE[", "")
    proc = compile_alone("pkm_asym.c", layout, tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]
    text = c_kernel.kernel_text(definition)
    assert text.startswith(c_kernel.asymmetric_leg_ik(definition)) and c_kernel.KERNEL in text
    assert text.endswith(c_kernel.ASYMMETRIC_AFTER) and "#include" not in text
    assert (KERNEL_DIR / "pkm_asym.c").read_text().endswith(c_kernel.ASYMMETRIC_AFTER)
    proc = compile_alone("pkm_asym.c", c_kernel.layout_defines(outside_definition()), tmp_path)
    assert proc.returncode != 0 and "define the asymmetric layout" in proc.stderr, proc.stderr[-2000:]


def test_frame_evaluator_needs_its_layout(tmp_path):
    proc = compile_alone("pkm_frame.c", c_kernel.layout_defines(outside_definition()), tmp_path)
    assert proc.returncode != 0 and "define the full-frame layout" in proc.stderr, proc.stderr[-2000:]


def test_kernel_alone_needs_the_layout(tmp_path):
    """pkm_kernel.h stops with a clear error when the layout is missing (not a cascade of errors)."""
    proc = compile_alone("pkm_kernel.c", "/* no layout */\n", tmp_path)
    assert proc.returncode != 0 and "define the robot's layout" in proc.stderr, proc.stderr[-2000:]


def test_model_file_holds_the_text_after_the_include_line():
    for name, pasted in (("pkm_kernel.c", c_kernel.KERNEL), ("pkm_abi.c", c_kernel.ARTIFACT_ABI),
                         ("pkm_frame.c", c_kernel.FRAME_KERNEL)):
        text = (KERNEL_DIR / name).read_text()
        assert text.endswith(pasted) and "#include" not in pasted, name
        include = '#include "pkm_kernel.h"' if name == "pkm_kernel.c" else '#include "pkm_kernel.c"'
        assert text[:-len(pasted)].rstrip().endswith(include), name
    assert "static int pkm_core_evaluate(" in c_kernel.KERNEL and "int pkm_evaluate(" in c_kernel.ARTIFACT_ABI


def test_template_pieces_are_filled_once():
    """A piece's text is not scanned for markers or placeholders; a piece without a marker is an error."""
    definition = outside_definition()
    text = c_text.fill("CMakeLists.txt.in", definition, {"VERSION": "@VERSION@ pkm_X"})
    assert "project(pkm_RRR_mid VERSION @VERSION@ pkm_X LANGUAGES C)" in text
    assert "@PACKAGE_INIT@" in c_text.fill("pkm_XConfig.cmake.in", definition)     # CMake's own marker stays
    with pytest.raises(RuntimeError, match="no marker for NOT_THERE"):
        c_text.fill("CMakeLists.txt.in", definition, {"VERSION": "1", "NOT_THERE": "x"})


def test_setup_py_installs_the_c_files_and_the_modules_read_them(tmp_path):
    """The `pip install .` layout: setup.py's build_py into a fresh folder, then a Python whose
    path has only that folder for pkm_dynamics reads the kernel and every template from it."""
    src = tmp_path / "src"
    shutil.copytree(REPO / "pkm_dynamics", src / "pkm_dynamics",
                    ignore=shutil.ignore_patterns("__pycache__", "*.pyc", "*.so"))
    shutil.copy(REPO / "setup.py", src / "setup.py")
    lib = tmp_path / "lib"
    proc = subprocess.run([sys.executable, "setup.py", "-q", "build_py", "--build-lib", str(lib)], cwd=src,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    for name in ("pkm_kernel.c", "pkm_kernel.h", "pkm_abi.c", "pkm_frame.c", "pkm_redundant.c", "pkm_torsion.c",
                 "pkm_redundant_legs.c"):
        assert (lib / "pkm_dynamics" / "artifact" / "c" / name).is_file(), name
    for name in EXPORT_TEMPLATES:
        assert (lib / "pkm_dynamics" / "export" / "c" / name).is_file(), name
    probe = ("import sys\nfrom importlib import resources\n"
             "from pkm_dynamics.artifact import c_kernel\nfrom pkm_dynamics.export import c_text\n"
             "print(resources.files('pkm_dynamics'))\n"
             "print(len(c_kernel.KERNEL), len(c_kernel.ARTIFACT_ABI))\n"
             f"print(sum(len(c_text.template(n)) for n in {EXPORT_TEMPLATES!r}))\n")
    env = dict(os.environ, PYTHONPATH=str(lib))
    proc = subprocess.run([sys.executable, "-c", probe], cwd=tmp_path, env=env, capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr[-3000:]
    root, sizes, templates = proc.stdout.splitlines()[-3:]
    assert Path(root) == lib / "pkm_dynamics"
    assert sizes == f"{len(c_kernel.KERNEL)} {len(c_kernel.ARTIFACT_ABI)}"
    assert int(templates) == sum(len((EXPORT_DIR / n).read_text()) for n in EXPORT_TEMPLATES)


def test_exported_option_defaults_are_the_python_constants(tmp_path):
    """pkm_X_default_values() and the header's PKM_X_DEFAULT_* macros carry the runtime's constants
    (kinematics/ik.py, runtime/model.py, core/rotations.py), in the field order of pkm_X_options; the kernel's opts[] are
    its first five fields."""
    from pkm_dynamics.core import rotations
    from pkm_dynamics.kinematics import ik
    from pkm_dynamics.runtime import model
    from pkm_dynamics.export import export

    gcc = shutil.which("gcc")
    if not gcc:
        pytest.skip("no C compiler (gcc) on PATH")
    want = {"ik_tolerance": ik.IK_TOLERANCE, "plane_tolerance": ik.PLANE_TOLERANCE,
            "max_iterations": ik.MAX_ITERATIONS, "max_step": ik.MAX_STEP, "max_condition": model.MAX_CONDITION,
            "quaternion_tolerance": rotations.QUATERNION_TOLERANCE, "dof_tolerance": model.DOF_TOLERANCE}
    template = (EXPORT_DIR / "pkm_X.h").read_text()
    struct = template[template.index("typedef struct pkm_X_options {"):template.index("} pkm_X_options;")]
    fields = re.findall(r"double (\w+);", struct)
    assert fields == list(want) and tuple(fields[:5]) == c_kernel.OPTIONS
    out = export(REPO / "config" / "robots" / "3RRR.yaml", "c", tmp_path / "export")
    header = (out / "include" / "pkm_3RRR.h").read_text()
    for name, value in want.items():
        m = re.search(rf"^#define PKM_3RRR_DEFAULT_{name.upper()} (\S+)$", header, re.M)
        assert m and float(m.group(1)) == value, name
    probe = tmp_path / "probe.c"
    prints = "".join(f'    printf("%.17g\\n", v.options.{name});\n' for name in want)
    probe.write_text('#include "pkm_3RRR.h"\n#include <stdio.h>\nint main(void)\n{\n    pkm_3RRR_values v;\n'
                     '    int k;\n    pkm_3RRR_default_values(&v);\n' + prints
                     + '    for (k = 0; k < 5; k++) printf("%.17g\\n", v.packed_options[k]);\n    return 0;\n}\n')
    exe = tmp_path / "probe"
    proc = subprocess.run([gcc, *WARNINGS, "-I", str(out / "include"), str(probe), str(out / "src" / "pkm_3RRR.c"),
                           "-lm", "-o", str(exe)], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    printed = [float(x) for x in subprocess.run([str(exe)], capture_output=True, text=True, timeout=60).stdout.split()]
    assert printed == list(want.values()) + list(want.values())[:5]


def test_status_names_have_one_home(tmp_path):
    """The export's status codes: the kernel's (c_kernel.STATUS) first, then the API's; the C
    library's pkm_X_status_name() (compiled and run), the MATLAB export's v.status_names and the
    count PKM_X_N_STATUS all give the enum of the header template, and every code has a sentence."""
    from pkm_dynamics.export import export

    gcc = shutil.which("gcc")
    if not gcc:
        pytest.skip("no C compiler (gcc) on PATH")
    names = c_text.status_names()
    assert names[:len(c_kernel.STATUS)] == tuple(c_kernel.STATUS[k] for k in sorted(c_kernel.STATUS))
    assert names[6:8] == ("OTHER_ASSEMBLY_MODE", "OUTSIDE_JOINT_LIMITS") and names[13] == "NOT_INITIALISED"
    assert names[14:16] == ("FK_NOT_CONVERGED", "FK_OTHER_ASSEMBLY_MODE")       # pkm_X_forward_kinematics
    assert {names[code]: code for code in range(16, len(names))} == c_kernel.TORSION_STATUS     # pkm_torsion.c
    out = export(REPO / "config" / "robots" / "3RRR.yaml", "c", tmp_path / "c")
    header = (out / "include" / "pkm_3RRR.h").read_text()
    assert f"#define PKM_3RRR_N_STATUS {len(names)}\n" in header
    probe = tmp_path / "probe.c"
    probe.write_text('#include "pkm_3RRR.h"\n#include <stdio.h>\nint main(void)\n{\n    int k;\n'
                     '    for (k = 0; k <= PKM_3RRR_N_STATUS; k++)\n'
                     '        printf("%s|%s\\n", pkm_3RRR_status_name((pkm_3RRR_status)k),'
                     ' pkm_3RRR_status_string((pkm_3RRR_status)k));\n    return 0;\n}\n')
    exe = tmp_path / "probe"
    proc = subprocess.run([gcc, *WARNINGS, "-I", str(out / "include"), str(probe), str(out / "src" / "pkm_3RRR.c"),
                           "-lm", "-o", str(exe)], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    rows = [line.split("|") for line in subprocess.run([str(exe)], capture_output=True, text=True,
                                                       timeout=60).stdout.splitlines()]
    assert [r[0] for r in rows] == [*names, "UNKNOWN"]
    assert all(r[1] and r[1] != "unknown status" for r in rows[:-1]) and rows[-1][1] == "unknown status"
    matlab = export(REPO / "config" / "robots" / "3RRR.yaml", "matlab", tmp_path / "m")
    text = "\n".join(p.read_text() for p in sorted(matlab.glob("*.m")))
    assert "v.status_names = {" + ", ".join(f"'{n}'" for n in names) + "};" in text


@pytest.mark.parametrize("robot", ["4RRR", "7UPS"])
def test_redundant_evaluator_compiles_alone_without_warnings(robot, tmp_path):
    """pkm_redundant.c (the evaluate of a robot with actuation redundancy, after the kernel) for the
    layouts of the redundant test robots; a model's file holds its text after the kernel."""
    definition = load_definition(REPO / "test" / "robots" / "redundant" / f"{robot}.yaml")
    proc = compile_alone("pkm_redundant.c", c_kernel.layout_defines(definition), tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]
    text = (KERNEL_DIR / "pkm_redundant.c").read_text()
    assert text.endswith(c_kernel.REDUNDANT) and "static int pkm_core_evaluate(" in c_kernel.REDUNDANT
    assert c_kernel.kernel_text(definition).endswith(c_kernel.REDUNDANT)
