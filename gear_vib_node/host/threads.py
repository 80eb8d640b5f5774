"""Thread names the operating system shows (``top -H``, ``ps -L``, ``/proc/<pid>/task``).

Python's thread names live in Python only: every thread of the node shows as ``python``
to the OS, so a user who sees a core busy cannot tell the solver from the publisher or
the recorder. The node's own threads name themselves with ``name_this_thread``.
"""

from __future__ import annotations

import ctypes
import sys

PR_SET_NAME = 15  # prctl option (linux/prctl.h): the calling thread's name
MAX_NAME_BYTES = 15  # the kernel keeps 16 bytes, the terminating zero included

# the names of the threads that step the model (the node's and an offline run's) and that
# publish; the recorder's is recording.writer.RECORDER_THREAD, the page-cache hinter's
# recording.pagecache.HINT_THREAD
COMPUTE_THREAD = "gvn-compute"
PUBLISH_THREAD = "gvn-publish"

_LIBC = ctypes.CDLL(None, use_errno=True) if sys.platform.startswith("linux") else None


def name_this_thread(name: str) -> None:
    """Give the calling thread ``name`` (cut to 15 bytes) in the OS: Linux only, nothing
    elsewhere. A refusal changes nothing and raises nothing: the name is a label."""
    if _LIBC is not None:
        _LIBC.prctl(PR_SET_NAME, name.encode()[:MAX_NAME_BYTES], 0, 0, 0)
