"""What every verb shares: the parameter options (--preset, --params-file, --set), their
resolution, argument types and the exit codes.
"""

from __future__ import annotations

import argparse

from gear_vib_node.config.params import Params
from gear_vib_node.config.presets import DEFAULT_PRESET, PRESETS
from gear_vib_node.schema.tree import parse_assignment

EXIT_USAGE = 2


EXIT_FAILED = 1
EXIT_INTERRUPTED = 130  # stopped by SIGINT or SIGTERM, cleanly (128 + SIGINT)


def add_param_options(parser: argparse.ArgumentParser, scenario: bool = False) -> None:
    parser.add_argument("--preset", default=DEFAULT_PRESET, choices=sorted(PRESETS),
                        help=f"parameter preset (default {DEFAULT_PRESET})")
    if scenario:
        parser.add_argument("--scenario", metavar="F.yaml",
                            help="a timeline of live changes at simulated times "
                                 "(docs/SCENARIOS.md, scenarios/); sets scenario.file")
    parser.add_argument("--params-file", action="append", default=[], metavar="F",
                        help="YAML parameter file, nested or ROS ros__parameters form "
                             "(repeatable; later files win)")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="override one parameter, e.g. operating.speed_rpm=1200 "
                             "(repeatable; wins over files)")


def resolve_params(args: argparse.Namespace) -> Params:
    """Defaults -> preset -> files -> --set, validated."""
    overrides = dict(parse_assignment(a) for a in args.set)
    if getattr(args, "scenario", None):
        overrides["scenario.file"] = args.scenario
    return Params.resolve(args.preset, args.params_file, overrides)


def positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text}: allowed an integer of at least 1")
    return value


def port(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = -1
    if not 0 <= value <= 65535:
        raise argparse.ArgumentTypeError(f"{text}: allowed a port number in [0, 65535]")
    return value
