"""``python -m gear_vib_node``: the command line (see ``gear-vib --help``)."""

from gear_vib_node.cli import main

raise SystemExit(main())
