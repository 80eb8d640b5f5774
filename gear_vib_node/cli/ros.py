"""The verbs of the ROS graph: ``run`` (the node), ``topics``, ``echo`` and ``param``.
"""

from __future__ import annotations

import argparse

from gear_vib_node.cli.options import add_param_options, positive_int
from gear_vib_node.config.params import Params
from gear_vib_node.errors import UserError
from gear_vib_node.schema.tree import parse_assignment


def _build_ros(sub) -> None:
    node = sub.add_parser("run", help="start the ROS 2 node (arguments after --ros-args go "
                          "to ROS: -r __ns:=/gear, -p key:=value, --params-file F)")
    add_param_options(node, scenario=True)

    top = sub.add_parser("topics", help="list what the node publishes: types and QoS")
    top.add_argument("--wait", type=float, default=5.0, metavar="S",
                     help="longest wait for discovery to settle (default 5 s)")
    top.add_argument("--all", action="store_true", help="include /rosout and friends")
    top.add_argument("--doc", action="store_true",
                     help="print msgs_doc/README.md generated from msgs_doc/topics.yaml")

    echo = sub.add_parser("echo", help="subscribe to a topic and print a compact live view")
    echo.add_argument("topic", help="topic name, e.g. dte, /gear/acceleration, /diagnostics")
    echo.add_argument("--interval", type=float, default=1.0, metavar="S",
                      help="print every S seconds (default 1)")
    echo.add_argument("--count", type=positive_int, default=None, metavar="N",
                      help="stop after N messages (N >= 1)")
    echo.add_argument("--duration", type=float, default=0.0, metavar="S",
                      help="stop after S seconds")
    echo.add_argument("--wait", type=float, default=5.0, metavar="S",
                      help="discovery time before subscribing (default 5 s)")

    par = sub.add_parser("param", help="get, set, list or describe a running node's "
                         "parameters (what `ros2 param` does)")
    par.add_argument("action", choices=("list", "get", "set", "describe"))
    par.add_argument("node", help="the node, e.g. /gear_vib_node")
    par.add_argument("key", nargs="?", help="the parameter (get, set, describe)")
    par.add_argument("value", nargs="?", help="the new value (set), YAML: 1200, true, [0.1]")
    par.add_argument("--timeout", type=float, default=10.0, metavar="S")


def cmd_run(args: argparse.Namespace) -> int:
    """``gear-vib run``: the node, until SIGINT/SIGTERM."""
    from gear_vib_node.config.scenario import scenario_of
    from gear_vib_node.ros.node import check_ros_args, run

    overrides = dict(parse_assignment(a) for a in args.set)
    if args.scenario:
        overrides["scenario.file"] = args.scenario
    # fail fast, before ROS starts: the parameters and the scenario
    scenario_of(Params.resolve(args.preset, args.params_file, overrides))
    check_ros_args(args.ros_args)
    return run(overrides, args.ros_args, args.preset, args.params_file)


def cmd_topics(args: argparse.Namespace) -> int:
    """``gear-vib topics``: the live graph, or with --doc the generated msgs_doc page."""
    if args.doc:
        from gear_vib_node.pages.msgs_doc import render_readme

        print(render_readme(), end="")
        return 0
    from gear_vib_node.ros.tools import cmd_topics as topics

    return topics(args.wait, args.all)


def cmd_echo(args: argparse.Namespace) -> int:
    """``gear-vib echo``."""
    from gear_vib_node.ros.tools import cmd_echo as echo

    return echo(args.topic, args.interval, args.count or 0, args.duration, args.wait)


def cmd_param(args: argparse.Namespace) -> int:
    """``gear-vib param``: a running node's parameters."""
    from gear_vib_node.ros.tools import cmd_param as param

    if args.action in ("get", "set", "describe") and not args.key:
        raise UserError(f"param {args.action}: give the parameter, e.g. "
                        f"gear-vib param {args.action} /gear_vib_node operating.speed_rpm")
    if args.action == "set" and args.value is None:
        raise UserError("param set: give the value, e.g. gear-vib param set /gear_vib_node "
                        "operating.speed_rpm 1200")
    return param(args.action, args.node, args.key, args.value, args.timeout)


def build(sub) -> None:
    """Add the verbs' parsers."""
    _build_ros(sub)


VERBS = {"run": cmd_run, "topics": cmd_topics, "echo": cmd_echo, "param": cmd_param}
