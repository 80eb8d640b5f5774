"""What an export format is, and what it is handed.

A format (one module of this package, listed in ``__init__.py:FORMATS``) says its name,
what it writes, which of the export's options it takes, and writes a ``Plan`` into a
folder. The plan holds everything known before a sample is read: the members and their
splits, the typed labels with their units, the channels with their units and rates, and
the self-description (``Plan.meta``) every format stores in its own way.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from gear_vib_node.batch.export.members import Stream, recorded_streams, select
from gear_vib_node.batch.export.source import Source
from gear_vib_node.errors import UserError

DTYPES = ("float32", "float64")


@dataclass(frozen=True)
class Settings:
    """The export's options as given (None: not given). ``window_s``, ``hop_s`` (s),
    ``rows_per_file``, ``rate_hz`` (Hz), ``dtype`` and ``channels`` each belong to the
    formats that name them in ``ExportFormat.options``."""

    dtype: str | None = None
    window_s: float | None = None
    hop_s: float | None = None
    rows_per_file: int | None = None
    rate_hz: float | None = None
    channels: tuple[str, ...] = ()

    def given(self) -> list[str]:
        """The options given, by their names in ``ExportFormat.options``."""
        return [k for k, v in vars(self).items() if v not in (None, ())]


FLAGS = {"dtype": "--dtype", "window_s": "--window-s", "hop_s": "--hop-s",
         "rows_per_file": "--rows-per-file", "rate_hz": "--rate", "channels": "--channels"}


@dataclass
class Member:
    """One member to export: its manifest row, split, typed labels and parameters."""

    id: str
    index: int  # its place in the dataset (m00012 -> 12)
    path: Path
    split: str
    labels: dict[str, Any]
    params: dict[str, Any]


@dataclass
class Plan:
    """An export, decided: ``members`` in order, ``channels`` exported (names), their
    ``units`` and ``rates`` (Hz; None where members differ), ``label_kinds`` (column ->
    bool, int, float or str), ``label_units`` and ``meta`` (JSON-able: the dataset's spec
    and hash, the parameters common to every member, the splits, the settings)."""

    source: Source
    members: list[Member]
    channels: list[str]
    units: dict[str, str]
    rates: dict[str, float | None]
    label_kinds: dict[str, str]
    label_units: dict[str, str | None]
    settings: Settings
    meta: dict[str, Any] = field(default_factory=dict)

    def streams(self) -> Iterator[tuple[Member, list[Stream]]]:
        """Each member with its exported channels' streams, read one member at a time."""
        for m in self.members:
            yield m, select(recorded_streams(m.path, m.params), self.channels, m.id)


class ExportFormat:
    """A format of ``gear-vib export``; subclasses set the class attributes and write."""

    name: str = ""
    help: str = ""  # what it writes, for --help
    options: frozenset[str] = frozenset()  # the Settings fields it takes
    default_dtype: str = "float32"

    def channels(self, recorded: list[str], member: str) -> list[str] | None:
        """The channels this format always exports, given a member's ``recorded`` ones
        (None: the default, or ``--channels``)."""
        return None

    def check(self, plan: Plan, first: list[Stream]) -> None:
        """Refuse what this format cannot hold, before anything is written (``first``:
        the first member's streams)."""

    def write(self, plan: Plan, folder: Path) -> dict[str, str]:
        """Write the plan into ``folder`` (new, empty); return member id -> the file of
        the folder that holds it."""
        raise NotImplementedError

    def check_options(self, settings: Settings) -> None:
        """One line for an option this format does not take."""
        takes = ", ".join(FLAGS[o] for o in sorted(self.options)) or "none of them"
        for name in settings.given():
            if name not in self.options:
                raise UserError(f"{FLAGS[name]}: not an option of --format {self.name} "
                                f"(it takes {takes})")

    def dtype(self, settings: Settings) -> str:
        """The sample type written."""
        return settings.dtype or self.default_dtype
