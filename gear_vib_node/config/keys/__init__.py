"""The one parameter schema: every key, with its type, default, unit, range and
description, declared once by its owner and collected here.

The same table drives CLI ``--set key=value``, YAML parameter files (nested or the ROS
``/**: ros__parameters:`` form), validation, the ``gear-vib params`` listing,
docs/PARAMETERS.md and the node's ROS ``declare_parameter`` descriptors. The fault keys
are each fault kind's own (model/faults/); the QoS keys follow the topic contract
(msgs_doc/topics.yaml). Defaults are the paper's Table 2 pair (preset mo2025_table2);
config/presets.py documents every value the paper leaves out.
"""

from __future__ import annotations

from gear_vib_node.config.keys import bearing, measurement, model, run
from gear_vib_node.model import faults
from gear_vib_node.schema.param import Param

SCHEMA: dict[str, Param] = {
    p.key: p
    for p in (*model.PHYSICS, *bearing.BEARINGS, *faults.keys(), *measurement.SENSORS,
              *run.SCENARIO, *measurement.TACHO, *model.SWITCHES, *run.STREAM, *run.VIEW,
              *run.RECORD, *run.QOS)
}
