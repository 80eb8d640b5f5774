"""The ground truth in a recording's metadata: every change of the condition.

The condition topic carries, chunk by chunk, the fault severities, the speed and the
torque in force (msgs_doc). Each MCAP file also gets, when it is finished, one metadata
record ``gear_vib_condition``: the condition at its first chunk and at every chunk where a
value changed (``channels``: JSON list of names, ``units``: JSON list, ``changes``: JSON
list of rows, ``t`` first, simulation time in s). So the file alone says what was wrong
with the gear and from when, without decoding a message.
"""

from __future__ import annotations

import json

import numpy as np

from gear_vib_node.contract.channels import CONDITION
from gear_vib_node.contract.wire import Serialized, decode_multiarray

CONDITION_META = "gear_vib_condition"


class ConditionLog:
    """The condition rows of one file where anything but the time changed."""

    def __init__(self) -> None:
        self.rows: list[list[float]] = []

    def observe(self, msg: Serialized) -> None:
        """Take a condition message (absolute topic ending in ``condition``)."""
        dims, values = decode_multiarray(msg.data)
        # the data is flat: a chunk where a value changes has two or more rows
        for row in np.reshape(values, (dims[0][1], dims[1][1])):
            if not self.rows or list(row[1:]) != self.rows[-1][1:]:
                self.rows.append([float(x) for x in row])

    def record(self) -> dict[str, str]:
        """The metadata record (string to string)."""
        return {"channels": json.dumps(list(CONDITION)),
                "units": json.dumps([c.unit for c in CONDITION.values()]),
                "changes": json.dumps(self.rows)}


def parse_record(metadata: dict[str, str]) -> list[dict[str, float]]:
    """The rows of a ``gear_vib_condition`` record as dicts (channel -> value)."""
    names = json.loads(metadata["channels"])
    return [dict(zip(names, row, strict=True)) for row in json.loads(metadata["changes"])]
