"""CLI command ``export`` (registered by cli.py): a model for use outside Python.

Usage:

    pkm-dynamics export ROBOT --lang c --out DIR        # C99 project (CMake, header, eval tool)
    pkm-dynamics export ROBOT --lang matlab --out DIR   # MATLAB/Octave .m functions
    pkm-dynamics export ROBOT --lang mjcf --out DIR     # MuJoCo model (pkm_dynamics.export.mjcf)
"""

from pkm_dynamics.export import export


def add_commands(subparsers, commands):
    x = subparsers.add_parser("export", help="export a model as a C99 library, MATLAB/Octave functions or MJCF")
    x.add_argument("robot", help="robot name in config/robots or a definition YAML path")
    x.add_argument("--lang", required=True, choices=("c", "matlab", "mjcf"), help="what to write")
    x.add_argument("--out", required=True, help="output folder (created; files of the export are overwritten)")
    x.add_argument("--model-dir", help="folder of precompiled models")
    x.add_argument("--parameters", type=int, choices=(1, 2), default=2,
                   help="dynamics parameter form of the values: 1 mass/CoM/inertia about the CoM, 2 first moments "
                        "and inertia about the frame origin (default)")
    commands["export"] = cmd_export


def cmd_export(args):
    out = export(args.robot, args.lang, args.out, model_dir=args.model_dir, parameters=args.parameters)
    print(f"exported {args.robot} ({args.lang}) -> {out}")
    return 0
