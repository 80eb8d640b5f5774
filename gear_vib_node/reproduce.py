"""``python -m gear_vib_node.reproduce``: every figure and number of docs/REPRODUCTION.md.

The public entry point of the reproduction (the Makefile's ``make reproduce`` and the
docs call it by this name); the study itself is gear_vib_node/studies/reproduce.py.
"""

from gear_vib_node.studies.reproduce import main

if __name__ == "__main__":
    raise SystemExit(main())
