"""The ``gear-vib`` command line.

Every failure the user can cause (a bad key, value, file or path) ends with exit code 2
and one clear line on stderr (errors.UserError, caught by type); nothing is half-written.
A missing optional extra is one line naming the command that installs it. Warnings reach
the user as one line each. A closed pipe (``gear-vib info x | head``) ends the command
quietly.

A verb lives in one module of this package, which adds its parser (``build``) and maps
its name to its function (``VERBS``); ``VERB_MODULES`` lists the modules, in the order of
``gear-vib --help``.
"""

from __future__ import annotations

import argparse
import os
import sys
import warnings
from collections.abc import Callable, Sequence

from gear_vib_node import __version__
from gear_vib_node.cli import (
    batch,
    bearings,
    export,
    figures,
    params,
    pod,
    recordings,
    ros,
    simulate,
)
from gear_vib_node.cli.options import EXIT_USAGE
from gear_vib_node.errors import UserError
from gear_vib_node.host.extras import missing_extra

VERB_MODULES = (simulate, ros, recordings, batch, pod, export, figures, params, bearings)
VERBS: dict[str, Callable[[argparse.Namespace], int]] = {
    name: command for module in VERB_MODULES for name, command in module.VERBS.items()}
COMMANDS = tuple(VERBS)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``gear-vib``."""
    parser = argparse.ArgumentParser(
        prog="gear-vib",
        description="Helical gear pair vibration (Mo et al. 2025, 7-DOF model).")
    parser.add_argument("--version", action="version", version=f"gear-vib {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    for module in VERB_MODULES:
        module.build(sub)
    return parser


def _one_line_warnings(message, category, filename, lineno, file=None, line=None) -> None:
    print(f"gear-vib: warning: {message}", file=sys.stderr)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    ros_args: list[str] = []
    if argv[:1] == ["run"] and "--ros-args" in argv:
        i = argv.index("--ros-args")
        argv, ros_args = argv[:i], argv[i:]
    args = build_parser().parse_args(argv)
    args.ros_args = ros_args
    shown = warnings.showwarning
    warnings.showwarning = _one_line_warnings
    try:
        return VERBS[args.command](args)
    except UserError as exc:
        print(f"gear-vib: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except ModuleNotFoundError as exc:
        hint = missing_extra(exc, args.command)
        if hint is None:
            raise
        print(f"gear-vib: error: {hint}", file=sys.stderr)
        return EXIT_USAGE
    except BrokenPipeError:
        # the reader went away (| head): stop quietly, and keep Python's exit flush quiet
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0
    finally:
        warnings.showwarning = shown


if __name__ == "__main__":
    raise SystemExit(main())
