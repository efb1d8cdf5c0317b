"""The README tells venv users what the venv's ROS 2 is: libraries from PyPI wheels, with no
`ros2` command line (`ros2 run`, `ros2 topic`, `ros2 launch`), and which executables to start
instead. The facts it states are checked on the venv this suite runs in."""

import importlib.util
import re
import sys
from pathlib import Path

README = Path(__file__).resolve().parent.parent / "README.md"
EXECUTABLES = ("pkm_dynamics_node", "pkm_dynamics_sim", "pkm-dynamics")


def venv_paragraph():
    """The paragraph of the README that introduces the venv (the one after `make demo`)."""
    text = README.read_text()
    after = text.split("make demo", 1)[1]
    paragraphs = [p for p in after.split("\n\n") if "venv" in p and "ros2" in p]
    assert paragraphs, "README: no paragraph about the venv's ros2 command line after `make demo`"
    return " ".join(paragraphs[0].split())


def test_readme_says_the_venv_has_no_ros2_command_line():
    text = venv_paragraph()
    assert re.search(r"not the `ros2` command line", text), text
    for command in ("ros2 run", "ros2 topic", "ros2 launch"):
        assert f"`{command}`" in text, (command, text)
    for exe in EXECUTABLES:
        assert f"`{exe}" in text, (exe, text)
    assert "ros_env.sh" in text, text


def test_the_venv_is_as_the_readme_says():
    if sys.prefix == sys.base_prefix:
        return                       # not a venv (a ROS install): the paragraph does not apply
    bin_dir = Path(sys.executable).parent
    assert not (bin_dir / "ros2").exists()
    assert importlib.util.find_spec("ros2cli") is None
    for exe in EXECUTABLES:
        assert (bin_dir / exe).is_file(), exe
