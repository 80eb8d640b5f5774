"""The verbs of recordings: ``info``, ``recover`` and ``replay``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from gear_vib_node.cli.options import EXIT_FAILED
from gear_vib_node.config.keys.run import COMPRESSION_NAMES
from gear_vib_node.errors import ParamError


def _build_recording(sub) -> None:
    inf = sub.add_parser("info", help="what a recording holds: topics, counts, sample span, "
                         "start time, parameters, size, compression")
    inf.add_argument("path", help="an .mcap file, a split set or a recording directory")

    rec = sub.add_parser("recover", help="repair a recording whose writer was killed: a "
                         "clean copy of a file, or a bag directory repaired in place")
    rec.add_argument("path", help="the damaged .mcap file, split set or bag directory")
    rec.add_argument("--out", help="the copy (default: <name>.recovered.mcap; a bag is "
                     "repaired in place)")
    rec.add_argument("--compression", choices=COMPRESSION_NAMES, default="zstd")
    rec.add_argument("--force", action="store_true", help="overwrite --out if it exists")

    rep = sub.add_parser("replay", help="publish a recording on its topics (like ros2 bag "
                         "play)")
    rep.add_argument("path", help="an .mcap file, a split set or a recording directory")
    rep.add_argument("--rate", type=float, default=1.0, help="time scale (default 1)")
    rep.add_argument("--loop", action="store_true", help="start again at the end")
    rep.add_argument("--topics", nargs="+", metavar="TOPIC", help="only these topics")
    rep.add_argument("--clock", action="store_true", help="publish /clock (log time)")
    rep.add_argument("--reliable", action="store_true",
                     help="publish every topic reliable, whatever was recorded")
    rep.add_argument("--delay", type=float, default=1.0, metavar="S",
                     help="wait up to S seconds for every topic to have a subscriber "
                          "before the first message (default 1)")


def cmd_info(args: argparse.Namespace) -> int:
    """``gear-vib info``."""
    from gear_vib_node.recording.tools import info

    print(info(args.path).render())
    return 0


# replay's pace against the recording's: slower would sit for hours between messages,
# faster than any subscriber takes them
MIN_RATE, MAX_RATE = 1e-3, 1e3
MAX_DELAY_S = 3600.0  # the longest wait for subscribers before the first message


def cmd_recover(args: argparse.Namespace) -> int:
    """``gear-vib recover``: a clean copy, or a bag repaired in place."""
    from gear_vib_node.recording.tools import recover

    n, files = recover(Path(args.path), Path(args.out) if args.out else None,
                       args.compression, args.force)
    where = args.out or args.path
    if n == 0:
        print(f"gear-vib: error: recover {args.path}: nothing was recoverable (no complete "
              f"chunk in {files} file(s))", file=sys.stderr)
        return EXIT_FAILED
    print(f"recovered {where}: {n} messages from {files} file(s)")
    return 0


def cmd_replay(args: argparse.Namespace) -> int:
    """``gear-vib replay``."""
    if not MIN_RATE <= args.rate <= MAX_RATE:
        raise ParamError(f"--rate: {args.rate:g} is out of range; allowed [{MIN_RATE:g}, "
                         f"{MAX_RATE:g}] (times the recorded pace)")
    if not 0.0 <= args.delay <= MAX_DELAY_S:
        raise ParamError(f"--delay: {args.delay:g} s is out of range; allowed [0, "
                         f"{MAX_DELAY_S:g}] s")
    from gear_vib_node.ros.replay import replay

    return replay(args.path, args.rate, args.loop, args.topics, args.clock, args.reliable,
                  args.delay)


def build(sub) -> None:
    """Add the verbs' parsers."""
    _build_recording(sub)


VERBS = {"info": cmd_info, "recover": cmd_recover, "replay": cmd_replay}
