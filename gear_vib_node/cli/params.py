"""``gear-vib params``: every parameter with its value, unit, range and meaning, as a table,
YAML, JSON or the markdown of docs/PARAMETERS.md.
"""

from __future__ import annotations

import argparse

from gear_vib_node.cli.options import add_param_options, resolve_params
from gear_vib_node.config.keys import SCHEMA
from gear_vib_node.pages.parameters import parameters_markdown, show_value


def cmd_params(args: argparse.Namespace) -> int:
    """``gear-vib params``: every key with its resolved value, unit, range, description."""
    import json

    import yaml

    from gear_vib_node.schema.tree import unflatten

    params = resolve_params(args)
    if args.format == "json":
        print(json.dumps(params.values, indent=2, sort_keys=True))
    elif args.format == "markdown":
        print(parameters_markdown(params), end="")
    elif args.format == "yaml":
        print(yaml.safe_dump(unflatten(params.values), sort_keys=True), end="")
    else:
        print(f"{'key':40s} {'value':>14s} {'unit':9s} {'live':4s} {'range':24s} description")
        for key, spec in SCHEMA.items():
            live = "live" if spec.live else "    "
            print(f"{key:40s} {show_value(params[key]):>14s} {spec.unit:9s} {live} "
                  f"{spec.range_text():24s} {spec.description}")
    return 0


def build(sub) -> None:
    """Add the verb's parser."""
    par = sub.add_parser("params", help="list every parameter: value, unit, range, meaning")
    par.add_argument("--format", choices=("table", "yaml", "json", "markdown"),
                     default="table", help="markdown is docs/PARAMETERS.md")
    add_param_options(par)


VERBS = {"params": cmd_params}
