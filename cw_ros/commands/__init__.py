"""The ``crosswind`` command line: offline tools that need no ROS graph.

Each command group is a module of this package exposing ``register(subparsers)``, which adds
its parser and sets ``func`` to a callable taking the parsed arguments and returning an exit
status.  Groups are listed in ``COMMAND_GROUPS``.  This package sits at the top of the layers,
beside ``nodes``: it may import any layer except rclpy.
"""

import argparse
import importlib
import sys

from cw_ros import __version__

COMMAND_GROUPS = (
    "cw_ros.commands.surfaces",   # crosswind surfaces build|show
    "cw_ros.commands.bags",       # crosswind bags synth-storm|analyze|import-csv
    "cw_ros.commands.site",       # crosswind site calibrate
    "cw_ros.commands.analyze",    # crosswind analyze hht
)


def build_parser():
    """Return the top-level parser with every available command group registered."""
    parser = argparse.ArgumentParser(
        prog="crosswind",
        description="Crosswind warnings for road and rail traffic: offline tools.",
    )
    parser.add_argument("--version", action="version", version=f"crosswind {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMAND_GROUPS:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name != name:  # a real missing dependency inside the module: report it
                raise
            continue  # the group is not built yet
        module.register(subparsers)
    return parser


def main(argv=None):
    """Entry point of ``crosswind``; returns the process exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    args.argv = list(sys.argv[1:] if argv is None else argv)   # recorded by what it writes
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except (ValueError, OSError) as exc:
        print(f"crosswind {args.command}: error: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
