"""``python -m gear_vib_node [--preset P] [--set k=v] [--ros-args ...]``: start the node.

The same as ``gear-vib run``. A first argument naming another command
(``python -m gear_vib_node simulate ...``) runs that command instead.
"""

import sys

from gear_vib_node.cli import main
from gear_vib_node.cli.main import COMMANDS

args = sys.argv[1:]
raise SystemExit(main(args if args[:1] and args[0] in COMMANDS else ["run", *args]))
