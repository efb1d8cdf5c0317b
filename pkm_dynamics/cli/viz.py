"""CLI commands to see a robot: ``urdf`` and ``show`` (registered by cli.py's _EXTENSIONS).

    pkm-dynamics urdf ROBOT [--ros2-control] > robot.urdf
    pkm-dynamics show ROBOT [--pose X Y Z QX QY QZ QW | --pose-euler X Y Z A B C] --out robot.png
    pkm-dynamics show ROBOT --trajectory --out robot.gif [--frames 40]

Both read only the definition (no generated model is needed).
"""

import sys

from pkm_dynamics.core.rotations import euler_to_matrix, matrix_to_quaternion
from pkm_dynamics.definition.load import load_definition, resolve_robot
from pkm_dynamics.export.urdf import urdf_text
from pkm_dynamics.viz import show
from pkm_dynamics.viz.show import check_folder


def add_commands(subparsers, commands):
    u = subparsers.add_parser("urdf", help="URDF of the legs and the platform (loops closed through leg 1)")
    u.add_argument("robot", help="robot name in config/robots or a definition YAML path")
    u.add_argument("--ros2-control", action="store_true",
                   help="append a <ros2_control> system with an effort command interface per actuator")
    u.add_argument("--out", help="file to write (default: stdout)")
    commands["urdf"] = cmd_urdf

    s = subparsers.add_parser("show", help="3-D drawing at a pose (PNG) or along the built-in trajectory (GIF)")
    s.add_argument("robot", help="robot name in config/robots or a definition YAML path")
    pose = s.add_mutually_exclusive_group()
    pose.add_argument("--pose", nargs=7, type=float, metavar=("X", "Y", "Z", "QX", "QY", "QZ", "QW"),
                      help="position (m) and unit quaternion (default: home)")
    pose.add_argument("--pose-euler", nargs=6, type=float, metavar=("X", "Y", "Z", "A", "B", "C"),
                      help="position (m) and Euler angles (rad) in the robot's convention")
    s.add_argument("--trajectory", action="store_true", help="animate the built-in smooth trajectory (GIF)")
    s.add_argument("--frames", type=int, default=40, help="GIF frames (default 40, 2..500)")
    s.add_argument("--out", required=True, help="robot.png (a pose) or robot.gif (--trajectory)")
    commands["show"] = cmd_show


def _definition(robot):
    return load_definition(resolve_robot(robot))


def cmd_urdf(args):
    if args.out:
        check_folder(args.out)
    text = urdf_text(_definition(args.robot), ros2_control=args.ros2_control)
    if args.out:
        with open(args.out, "w") as f:
            f.write(text)
    else:
        sys.stdout.write(text)
    return 0


def _pose(args, definition, values):
    if args.pose:
        return args.pose[:3], args.pose[3:]
    if args.pose_euler:
        return args.pose_euler[:3], matrix_to_quaternion(euler_to_matrix(args.pose_euler[3:], definition.euler))
    return values.home_position, matrix_to_quaternion(values.home_rotation)


def cmd_show(args):
    show.check_output(args.out, args.trajectory)
    definition = _definition(args.robot)
    values = definition.values()
    if args.trajectory:
        if args.pose or args.pose_euler:
            raise show.ShowError("--trajectory draws the built-in trajectory: give no --pose")
        if not 2 <= args.frames <= 500:
            raise show.ShowError(f"--frames must be within 2..500, got {args.frames}")
        n = show.show_trajectory(definition, values, args.out, frames=args.frames)
        print(f"{definition.name}: {n} frames -> {args.out}")
    else:
        position, quaternion = _pose(args, definition, values)
        show.show_pose(definition, values, position, quaternion, args.out)
        print(f"{definition.name} -> {args.out}")
    return 0
