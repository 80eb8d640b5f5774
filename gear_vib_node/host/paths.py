"""Paths the user names for outputs: where their missing folders would go, and whether a
command may write there.

Every command checks its outputs the same way, before it computes anything
(``check_output``): a name the file system can hold, of the command's own kind (its
suffix), never one of the command's inputs, not a folder where a file goes (or the
reverse), and in a place that can be written (a probe file is made and removed there).
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterable
from pathlib import Path

from gear_vib_node.errors import UserError, shorten

NAME_MAX = 255  # bytes of one name in a path (Linux, most file systems)
PATH_MAX = 4096  # bytes of a whole path
IMAGE_SUFFIXES = (".png", ".pdf", ".svg", ".jpg", ".jpeg")  # what the figures save as


def existing_folder(path: Path) -> Path:
    """The nearest folder of ``path`` that exists (where its missing folders would go)."""
    folder = Path(path).parent
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent
    return folder


def same_file(a: Path, b: Path) -> bool:
    """Whether two paths name the same file (through links and relative parts)."""
    try:
        if a.exists() and b.exists():
            return os.path.samefile(a, b)
        return a.resolve() == b.resolve()
    except OSError:
        return False


def check_output(path: str | Path, flag: str = "--out", *, suffixes: Iterable[str] = (),
                 inputs: Iterable[str | Path] = (), folder: bool = False) -> Path:
    """``path`` as an output of ``flag``, or a UserError naming the flag, the value and
    what is allowed. ``suffixes``: the output's kinds (``.csv``); ``inputs``: what the
    command reads, which it must never overwrite; ``folder``: the output is a folder."""
    path = Path(path)
    _check_name(path, flag)
    allowed = tuple(s.lower() for s in suffixes)
    if allowed and path.suffix.lower() not in allowed:
        raise UserError(f"{flag} {shorten(str(path))}: not a name ending in "
                        f"{' or '.join(allowed)}; allowed: e.g. out{allowed[0]}")
    for source in inputs:
        if same_file(path, Path(source)):
            raise UserError(f"{flag} {shorten(str(path))}: is an input of the command; "
                            "allowed: another name (an output never overwrites an input)")
    if folder and path.exists() and not path.is_dir():
        raise UserError(f"{flag} {shorten(str(path))}: is a file; allowed: a folder")
    if not folder and path.is_dir():
        raise UserError(f"{flag} {shorten(str(path))}: is a directory; allowed: a file name")
    _check_writable(path if folder and path.is_dir() else existing_folder(path), path, flag)
    return path


def _check_name(path: Path, flag: str) -> None:
    if len(os.fsencode(str(path))) > PATH_MAX:
        raise UserError(f"{flag} {shorten(str(path))}: the path is "
                        f"{len(os.fsencode(str(path)))} bytes long; allowed at most {PATH_MAX}")
    for part in path.parts:
        size = len(os.fsencode(part))
        if size > NAME_MAX:
            raise UserError(f"{flag} {shorten(str(path))}: the name {shorten(part, 40)} is "
                            f"{size} bytes long; allowed at most {NAME_MAX} bytes per name")


def _check_writable(where: Path, path: Path, flag: str) -> None:
    """A probe file can be made in ``where`` (and is removed at once)."""
    if not where.is_dir():
        raise UserError(f"{flag} {shorten(str(path))}: {where} is not a folder")
    probe = where / f".gear_vib_probe-{os.getpid()}"
    try:
        probe.write_bytes(b"")
    except OSError as exc:
        raise UserError(f"{flag} {shorten(str(path))}: cannot write there "
                        f"({exc.strerror or exc})") from exc
    finally:
        with contextlib.suppress(OSError):
            probe.unlink(missing_ok=True)
