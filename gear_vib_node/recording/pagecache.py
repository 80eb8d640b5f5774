"""A file streamed to disk without filling the page cache.

A recording writes 10-15 MB per simulated second, GBs per minute at factor 0, and reads
none of it back. Left to the kernel, every written page stays cached until memory runs
short: the cache grows by the recording's size, evicting what other programs had cached,
and every write needs fresh pages. On this project's 2-core VM, writing 2.6 GB in 0.73 MB
chunks took the writing thread 0.38-0.80 ms of kernel CPU a chunk over the file and
0.97-1.13 ms over its last 1000 chunks; with the window, 0.14-0.15 and 0.13-0.14 ms, and
0.21 ms for the whole process, the hinting thread's included. Counting every CPU's kernel
time until the file is on the disk and its pages freed: 0.22 against 0.47 ms a chunk,
and 0.20 against 0.23 ms for a file of 0.2 GB (bench/bench_recording.py,
long_write_kernel). The node recording at factor 0 ran at 34.4x real time against
19.0x without the window (bench_recording.py --baseline f5e63ae, 3 alternating rounds).

``StreamedOut`` keeps the file's cached pages to about two windows: after every
``WINDOW_BYTES`` written it asks the kernel (POSIX_FADV_DONTNEED: on Linux this starts
the writeback of what is dirty in the range, then drops what is clean) to write out the
newest window and to forget the one before, whose writeback it asked for one window
earlier. Pages still being written are skipped, and reclaimed as usual later. Nothing is
lost or delayed for readers: a dropped page is read back from the disk.

The hint is given by one background thread (``gvn-pagecache``), on a duplicate of the
file's descriptor, so that the writer, the node's publish thread at factor 0, does not
wait for the writeback to be queued: 0.10 ms a chunk of the writer's kernel CPU saved
against hints given inline (0.15 against 0.25 ms). The thread takes the interpreter lock
once per window. Where the OS has no posix_fadvise, or the file is not a regular one (a
pipe), nothing is done.
"""

from __future__ import annotations

import contextlib
import os
import queue
import stat
import threading

from gear_vib_node.host.threads import name_this_thread

WINDOW_BYTES = 8 << 20  # written between two hints: ~13 chunks at the defaults
HINT_THREAD = "gvn-pagecache"  # the hinting thread's name in the OS (osthreads.py)


def _hint(fd: int, start: int, length: int) -> None:
    """Write out and drop ``length`` bytes of ``fd``'s cached pages from ``start``. A
    refusal changes nothing and raises nothing: the hint saves work, nothing needs it."""
    with contextlib.suppress(OSError):
        os.posix_fadvise(fd, start, length, os.POSIX_FADV_DONTNEED)


class _Hinter:
    """The background thread that gives the hints, started on the first one."""

    def __init__(self):
        self.reset()

    def reset(self) -> None:
        """No thread yet and nothing queued: also what a forked child starts with (its
        parent's thread does not run in it)."""
        self._lock = threading.Lock()
        self._queue: queue.Queue[tuple[int, int, int]] = queue.Queue()
        self._thread: threading.Thread | None = None

    def submit(self, fd: int, start: int, length: int) -> None:
        """Give the hint in the background, on a duplicate of ``fd`` (the writer may
        close its own before the hint is given); here, if no descriptor is left."""
        try:
            dup = os.dup(fd)
        except OSError:  # EMFILE: no descriptor to spare
            _hint(fd, start, length)
            return
        with self._lock:
            if self._thread is None:
                self._thread = threading.Thread(target=self._serve, name="pagecache",
                                                daemon=True)
                self._thread.start()
        self._queue.put((dup, start, length))

    def drain(self) -> None:
        """Wait until every hint given so far has reached the kernel."""
        self._queue.join()

    def _serve(self) -> None:
        name_this_thread(HINT_THREAD)
        while True:
            fd, start, length = self._queue.get()
            try:
                _hint(fd, start, length)
            finally:
                os.close(fd)
                self._queue.task_done()


_HINTER = _Hinter()
if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_HINTER.reset)


def drain() -> None:
    """Wait until the hints of every StreamedOut so far have reached the kernel."""
    _HINTER.drain()


class StreamedOut:
    """Hints the kernel, as a file descriptor is written sequentially, to write out and
    drop what lies more than a window behind (see the module docstring). ``window`` 0:
    no hints."""

    def __init__(self, fd: int, offset: int = 0, window: int = WINDOW_BYTES):
        self._fd = fd
        self.window = window
        self._hinted = offset  # where the newest window whose writeback was asked for starts
        self._kept = offset  # everything before this was dropped
        # only a regular file has pages to drop (a pipe refuses the hint: ESPIPE)
        self.enabled = (window > 0 and hasattr(os, "posix_fadvise")
                        and stat.S_ISREG(os.fstat(fd).st_mode))

    def advance(self, offset: int) -> None:
        """The file is written up to ``offset`` (bytes): past a window, ask for the
        newest window's writeback and drop the one before it."""
        if not self.enabled or offset - self._hinted < self.window:
            return
        _HINTER.submit(self._fd, self._kept, offset - self._kept)
        self._kept, self._hinted = self._hinted, offset
