"""The channel vocabulary shared by npz, ROS arrays, MCAP and plots.

Each channel has a name, a unit and a description. The model's own channels come from
model/outputs.py (the compiled model fills them, less ``t``, in that order); this module
adds the time column, the condition's (the ground truth), the tachometer's and the
sensors', and makes the layout labels such as ``t[s],dte_loa[m]``. Channels are only
ever added, never renamed. Pure Python: no numba, no ROS.
"""

from __future__ import annotations

from gear_vib_node.model import faults
from gear_vib_node.model.outputs import MODEL_CHANNELS, OUTPUTS
from gear_vib_node.schema.channel import Channel

__all__ = ["CHANNELS", "CONDITION", "CONDITION_KEYS", "OUTPUTS", "SENSOR", "Channel"]

CHANNELS: dict[str, Channel] = {
    c.name: c
    for c in (Channel("t", "s", "simulation time of the sample; t = 0 at the start of the "
                      "run"), *MODEL_CHANNELS)
}

# The ground truth of a chunk (the condition topic, the npz's condition table): channel
# name -> the parameter whose value in force it carries: the operating point, the
# roughness and every fault kind's live key (so nothing that can change while a run goes
# on is left out), each in its key's unit.
OPERATING_CONDITION = (
    Channel("speed_rpm", "rpm", "operating.speed_rpm in force: the mean pinion speed (a "
            "ramp's value in its course)"),
    Channel("pinion_torque", "N*m", "operating.pinion_torque in force: the nominal input "
            "torque (a ramp's value in its course)"),
    Channel("ra_um", "um", "surface.ra_um in force: the roughness Ra"),
)
_OPERATING_KEYS = ("operating.speed_rpm", "operating.pinion_torque", "surface.ra_um")


def _condition() -> tuple[dict[str, str], dict[str, Channel]]:
    keys = dict(zip((c.name for c in OPERATING_CONDITION), _OPERATING_KEYS, strict=True))
    channels = {"t": CHANNELS["t"], **{c.name: c for c in OPERATING_CONDITION}}
    for p in faults.condition_keys():
        name = p.key.removeprefix("fault.")
        keys[name] = p.key
        channels[name] = Channel(name, "1" if p.unit in ("-", "") else p.unit,
                                 f"{p.key} in force: {p.description}")
    return keys, channels


CONDITION_KEYS, CONDITION = _condition()


def condition_row(params, t: float, in_force: dict[str, float] | None = None
                  ) -> list[float]:
    """The condition channels (t first) at t (s) under params; ``in_force`` overrides
    channels whose value in force differs from the key's (the speed and torque in the
    middle of a ramp)."""
    over = in_force or {}
    return [t] + [float(over.get(name, params[key])) for name, key in CONDITION_KEYS.items()]


# where an accelerometer may sit (sensor.locations): on a bearing of the housing or on a
# body, along x, y or z
SENSOR_LOCATIONS = ("pinion_bearing", "gear_bearing", "pinion", "gear")
SENSOR_PLACES = tuple(f"{loc}.{axis}" for loc in SENSOR_LOCATIONS for axis in "xyz")

# The tachometer (tacho.py): its sampled pulse trains, and the table of its pulses
TACHO: dict[str, Channel] = {
    "t": CHANNELS["t"],
    "tacho_pinion": Channel("tacho_pinion", "V", "pinion tachometer: tacho.high_v for "
                            "tacho.duty of each pulse period from its rising edge, else 0 "
                            "(0 throughout without a pinion tachometer)"),
    "tacho_gear": Channel("tacho_gear", "V", "gear tachometer, likewise"),
}
PULSES: dict[str, Channel] = {
    "t": Channel("t", "s", "simulation time of the pulse's rising edge, between samples "
                 "(cubic Hermite on the angle and speed channels)"),
    "shaft": Channel("shaft", "1", "0: the pinion's tachometer, 1: the gear's"),
    "pulse": Channel("pulse", "1", "the pulse's index on its shaft: whole pulse periods "
                     "from tacho.angle_deg at the shaft's angle 0"),
}


def _sensor_channels() -> dict[str, Channel]:
    """The sensor topic's columns: t, then per accelerometer (measurement/chain.py) its
    reading in m/s^2 (named after its place, pinion_bearing_y) and in volts (_v)."""
    out = {"t": Channel("t", "s", "simulation time of the sensor sample: every "
                        "sensor.decimation-th output sample, k / output.sample_rate_hz")}
    for place in SENSOR_PLACES:
        location, axis = place.split(".")
        name = place.replace(".", "_")
        where = (f"on the housing at the {location.replace('_', ' ')}" if "bearing" in
                 location else f"on the {location} itself")
        out[name] = Channel(name, "m/s^2", f"accelerometer {where}, along {axis}: the ADC's "
                            "reading over the sensitivity")
        out[f"{name}_v"] = Channel(f"{name}_v", "V", f"accelerometer {where}, along {axis}: "
                                   "the voltage the ADC quantised")
    return out


SENSOR: dict[str, Channel] = _sensor_channels()


def sensor_columns(locations: list[str] | tuple[str, ...], output: str) -> list[str]:
    """The sensor topic's columns after ``t``: per entry of sensor.locations its reading
    in m/s^2 (``acceleration``), in volts (``volts``: ``_v``) or both, in that order."""
    out = []
    for place in locations:
        name = place.replace(".", "_")
        if output in ("acceleration", "both"):
            out.append(name)
        if output in ("volts", "both"):
            out.append(f"{name}_v")
    return out


# the npz (runtime/outlets.NpzOutlet): its pulse columns' names -> the pulse table's
NPZ_PULSES = {"pulse_t": "t", "pulse_shaft": "shaft", "pulse_index": "pulse"}
NPZ_PREFIXES = {"sensor_": SENSOR, "condition_": CONDITION}  # npz name = prefix + channel


def npz_channel(name: str) -> Channel | None:
    """The channel of an npz array by its name there: a model channel or tacho level
    (``acc_y1``, ``tacho_pinion``), a sensor column (``sensor_t``,
    ``sensor_pinion_bearing_y``), a pulse column (``pulse_t``) or a condition channel
    (``condition_speed_rpm``); None for any other name (the metadata)."""
    if name in CHANNELS:
        return CHANNELS[name]
    if name in TACHO:
        return TACHO[name]
    if name in NPZ_PULSES:
        return PULSES[NPZ_PULSES[name]]
    for prefix, vocab in NPZ_PREFIXES.items():
        if name.startswith(prefix) and name.removeprefix(prefix) in vocab:
            return vocab[name.removeprefix(prefix)]
    return None


def vocabulary(kind: str) -> dict[str, Channel]:
    """The channels a topic of this msgs_doc kind may carry."""
    return {"condition": CONDITION, "tacho": TACHO, "pulses": PULSES, "sensor": SENSOR,
            "summary": {**CHANNELS, **SENSOR}}.get(kind, CHANNELS)


def unit(name: str) -> str:
    """The unit of a channel (``frequency`` is the spectra's bin column, in Hz)."""
    if name == "frequency":
        return "Hz"
    for vocab in (CHANNELS, CONDITION, TACHO, PULSES, SENSOR):
        if name in vocab:
            return vocab[name].unit
    raise KeyError(name)


def label(names: list[str] | tuple[str, ...]) -> str:
    """The MultiArray dim label for these channels, e.g. ``t[s],dte_loa[m]``."""
    return ",".join(f"{n}[{unit(n)}]" for n in names)


def parse_label(text: str) -> list[tuple[str, str]]:
    """Inverse of ``label``: [(name, unit), ...]."""
    out = []
    for part in text.split(","):
        name, _, u = part.partition("[")
        out.append((name, u.rstrip("]")))
    return out
