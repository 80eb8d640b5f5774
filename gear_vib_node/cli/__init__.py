"""The ``gear-vib`` command line: ``main`` (the console script), one module per family of
verbs."""

from gear_vib_node.cli.main import COMMANDS, build_parser, main

__all__ = ["COMMANDS", "build_parser", "main"]
