"""Write config/ros2_control/<robot>/{controllers.yaml, ros2_control.xml} for every robot in
config/robots (run after changing a definition's actuators; test/test_ros2_control.py checks that
the files are up to date):

    python tools/make_ros2_control.py
"""
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pkm_dynamics.definition.load import load_definition
from pkm_dynamics.export.urdf import controllers_yaml, ros2_control_block  # noqa: E402


def files_of(definition):
    """{file name: text} of one robot."""
    # (no double hyphen inside an XML comment: the option is named in words)
    xml = (f"<!-- <ros2_control> block of {definition.name}: paste into a URDF, or let "
           f"`pkm-dynamics urdf {definition.name}` add it (option ros2-control). One effort command interface per "
           f"actuator; mock_components/GenericSystem until a real hardware plugin is named. -->\n"
           + ros2_control_block(definition).replace("\n  ", "\n")[2:])
    return {"controllers.yaml": controllers_yaml(definition), "ros2_control.xml": xml}


def main():
    for path in sorted((ROOT / "config" / "robots").glob("*.yaml")):
        d = load_definition(path)
        out = ROOT / "config" / "ros2_control" / d.name
        out.mkdir(parents=True, exist_ok=True)
        for name, text in files_of(d).items():
            (out / name).write_text(text)
            print(out / name)


if __name__ == "__main__":
    main()
