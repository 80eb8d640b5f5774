"""The pages that commands write into (docs/FAULTS.md, docs/DIAGNOSTICS.md): generated
text lives between two markers, ``<!-- name:begin -->`` and ``<!-- name:end -->``, and
the prose around it is the author's."""

from __future__ import annotations

import sys
from pathlib import Path


def markers(name: str) -> tuple[str, str]:
    """The begin and end markers of the generated part ``name``."""
    return f"<!-- {name}:begin -->", f"<!-- {name}:end -->"


def write_between(doc: Path, name: str, text: str) -> None:
    """Put ``text`` between the markers ``name`` of ``doc``, keeping the rest."""
    begin, end = markers(name)
    body = doc.read_text()
    if begin not in body or end not in body:
        raise ValueError(f"{doc}: no {begin} ... {end} to write between")
    head, rest = body.split(begin, 1)
    _, tail = rest.split(end, 1)
    doc.write_text(f"{head}{begin}\n{text}\n{end}{tail}")


def say(text: str) -> None:
    """A progress line on stderr, at once."""
    print(text, file=sys.stderr, flush=True)
