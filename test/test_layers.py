"""The import contract of the stages (.importlinter): it holds, and it catches what it is for.

``lint-imports`` (import-linter, pinned in requirements.txt) checks three contracts: the stage
layers (a lower stage never imports a higher one; the front ends import neither each other nor
anything above them), a lean runtime (no SymPy, rclpy or generator below the loading layer), and
no import cycles between sibling modules.
"""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
LINT = [sys.executable, "-c", "import sys; from importlinter.cli import lint_imports_command as c; sys.exit(c())"]


def lint(root):
    env = {"PYTHONPATH": str(root), "PATH": "/usr/bin:/bin"}
    return subprocess.run(LINT + ["--config", str(root / ".importlinter"), "--no-cache"], cwd=root, env=env,
                          capture_output=True, text=True, timeout=300)


def test_the_import_contract_holds():
    out = lint(REPO)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-2000:]
    assert "Contracts: 3 kept, 0 broken." in out.stdout


@pytest.fixture
def package_copy(tmp_path):
    shutil.copytree(REPO / "pkm_dynamics", tmp_path / "pkm_dynamics",
                    ignore=shutil.ignore_patterns("__pycache__", "*.so", "msg", "srv"))
    shutil.copy(REPO / ".importlinter", tmp_path / ".importlinter")
    return tmp_path


@pytest.mark.parametrize("module,line,broken", [
    ("runtime/model.py", "from pkm_dynamics.loading import load_model", "Stages"),        # upward
    ("kinematics/ik.py", "from pkm_dynamics.export import mjcf", "Stages"),               # upward
    ("ros/convert.py", "from pkm_dynamics.sweep import evaluate", "Stages"),              # sideways
    ("runtime/native.py", "import sympy", "The runtime never imports"),                   # lean runtime
    ("definition/reader.py", "from pkm_dynamics.definition import load", "No import cycles"),  # cycle
])
def test_the_contract_fails_on_an_upward_import_a_heavy_runtime_or_a_cycle(package_copy, module, line, broken):
    path = package_copy / "pkm_dynamics" / module
    path.write_text(path.read_text() + f"\n\ndef _contract_probe():\n    {line}  # noqa\n")
    out = lint(package_copy)
    assert out.returncode != 0
    assert broken in out.stdout and "BROKEN" in out.stdout


# Dependencies that may be imported inside a function: heavy or optional ones, so that importing a
# module (or starting the CLI) does not load them. Each such import carries its reason as a comment.
LAZY = ("matplotlib", "PIL", "pandas", "dask", "distributed", "tqdm", "mcap", "mcap_ros2", "zstandard", "lz4",
        "rosbags", "mujoco", "pinocchio", "rclpy", "std_msgs", "builtin_interfaces", "yourdfpy",
        "pkm_dynamics.generator", "pkm_dynamics.sweep", "pkm_dynamics.ros.recording", "pkm_dynamics.export.mjcf")


def function_local_imports():
    import ast

    for path in sorted((REPO / "pkm_dynamics").rglob("*.py")):
        if path.name in ("__init__.py", "__main__.py") and path.parent.name == "pkm_dynamics":
            continue            # the package root is lazy on purpose (the interfaces import it)
        text = path.read_text()
        lines = text.splitlines()
        for fn in ast.walk(ast.parse(text)):
            if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
                for node in ast.walk(fn):
                    if isinstance(node, (ast.Import, ast.ImportFrom)):
                        module = node.module if isinstance(node, ast.ImportFrom) else node.names[0].name
                        yield path.relative_to(REPO), node.lineno, module or "", lines[node.lineno - 1]


def test_function_local_imports_are_heavy_or_optional_dependencies_with_a_reason():
    bad = [f"{p}:{n} {m}" for p, n, m, line in function_local_imports()
           if not (any(m == k or m.startswith(k + ".") for k in LAZY) and "#" in line)]
    generator_inside = [b for b in bad if b.startswith("pkm_dynamics/generator/") and "pkm_dynamics.generator" in b]
    assert [b for b in bad if b not in generator_inside] == []
