"""``bringup``: ``wind_stats`` and ``wind_warning`` in one process, from one parameter file.

``bringup [PARAMS.yaml] [--exit-on-error] [--ros-args ...]``: the file is a standard ROS 2
parameter file with a ``wind_stats:`` and a ``wind_warning:`` section (default: the shipped
``config/bringup.yaml``).  ``launch`` is not on PyPI; users with a full ROS 2 installation can
use ``launch/cw_ros.launch.py`` instead, which starts the same two nodes with the same file.
Both nodes share one executor thread (``cw_ros.nodes.common.spin_nodes``: rclpy's
``EventsExecutor`` on real time, the single-threaded one under ``use_sim_time``), and
``wind_warning`` takes the statistics ``wind_stats`` publishes directly, in the same callback,
instead of through DDS and the executor's queue (the topic is still published): a decision is
made as soon as its statistics exist, whatever else the executor has queued.

Both are lifecycle nodes (``cw_ros.nodes.lifecycle``): bringup drives each through configure
and activate, ``wind_stats`` first.  A bad site file, surface or parameter leaves that node
unconfigured with the reason logged, and the process keeps serving the lifecycle services, so
the file can be fixed and the node configured again (``~/change_state``) without a restart.
``--exit-on-error`` (the same as ``--ros-args -p exit_on_error:=true``) keeps the behaviour
scripts rely on: ``[FATAL] <reason>`` on stderr and exit status 2.
"""

import argparse
import sys

from rclpy.utilities import remove_ros_args

from cw_ros.nodes.common import resolve_config_path, spin_nodes
from cw_ros.nodes.wind_stats import WindStatsNode
from cw_ros.nodes.wind_warning import WindWarningNode

DEFAULT_PARAMS = "config/bringup.yaml"


def build_parser():
    """The parser of ``bringup``'s own options (``test/test_docs.py`` checks the docs by it)."""
    parser = argparse.ArgumentParser(prog="bringup", description=__doc__.split("\n\n")[0])
    parser.add_argument("params", nargs="?", default=DEFAULT_PARAMS, metavar="PARAMS.yaml",
                        help=f"ROS 2 parameter file (default {DEFAULT_PARAMS})")
    parser.add_argument("--exit-on-error", action="store_true",
                        help="a node that cannot be configured stops the process with [FATAL] "
                             "and exit status 2 (default: it stays unconfigured)")
    return parser


def main(args=None):
    """Run both nodes; return an exit status."""
    args = list(sys.argv if args is None else args)
    positional = remove_ros_args(args)[1:]
    cli = build_parser().parse_args(positional)   # -h: help, exit 0; a bad option: exit 2
    params = resolve_config_path(cli.params)
    user_ros_args = [a for a in args[1:] if a not in positional]
    if cli.exit_on_error:   # for every node of the process
        user_ros_args += ["--ros-args", "-p", "exit_on_error:=true"]
    built = []

    def stats():
        built.append(WindStatsNode())
        return built[-1]

    def warning():  # takes its statistics from the wind_stats above without the DDS hop
        return WindWarningNode(statistics_source=built[-1])

    # the file first, so that the user's own --ros-args -p NAME:=VALUE override it
    return spin_nodes([stats, warning],
                      [args[0], "--ros-args", "--params-file", params, *user_ros_args],
                      events=True)


if __name__ == "__main__":
    raise SystemExit(main())
