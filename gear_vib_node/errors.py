"""The project's typed exceptions: what the command line turns into one line and exit 2.

``UserError`` is a problem the user can fix (a key, a value, a file, a path), phrased
for them: it names what was wrong and what is allowed. The command line catches it by
type, never by matching message text.
"""

from __future__ import annotations


class UserError(Exception):
    """A problem the user can fix; its message is the one line shown."""


class ParamError(UserError, ValueError):
    """A parameter problem: it names the key, the value and the allowed range."""


class RecorderError(OSError):
    """The recording cannot go on (path not writable, disk full); names the path. Here,
    not in recording/, so that a run into an .npz can catch it without loading mcap."""


MAX_SHOWN = 60  # characters of a user's value shown in a message


def shorten(value: object, limit: int = MAX_SHOWN) -> str:
    """``repr`` of a value (strings quoted), cut to ``limit`` characters with its length
    said: a user's 5000-digit number or megabyte string never floods a message."""
    text = _safe_repr(value, limit)
    if len(text) <= limit:
        return text
    return f"{text[:limit]}... ({len(text)} characters)"


def _safe_repr(value: object, limit: int) -> str:
    # repr of a huge container is itself the problem: count, don't show
    if isinstance(value, (list, tuple, dict)) and len(value) > limit:
        return f"<{type(value).__name__} of {len(value)} items>"
    try:
        text = repr(value)
    except (RecursionError, ValueError):
        return f"<{type(value).__name__}>"
    return text
