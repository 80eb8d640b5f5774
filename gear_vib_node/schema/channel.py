"""What one channel is: a named signal with its unit and meaning. The vocabulary itself
is declared by the owners of the signals (model/outputs.py, contract/channels.py)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Channel:
    """One named signal: unit (SI) and what it is."""

    name: str
    unit: str
    description: str
