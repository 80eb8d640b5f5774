"""The channel vocabulary shared by npz, ROS arrays, MCAP and plots.

Each channel has a name, a unit and a description. This module owns the list: the
compiled model fills the channels (less ``t``) in the order of ``OUTPUTS``, which it
imports from here, and a layout label such as ``t[s],dte_loa[m]`` is made here.
Channels are only ever added, never renamed. Pure Python: no numba, no ROS.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Channel:
    """One named signal: unit (SI) and what it is."""

    name: str
    unit: str
    description: str


CHANNELS: dict[str, Channel] = {
    c.name: c
    for c in [
        Channel("t", "s", "simulation time of the sample; t = 0 at the start of the run"),
        Channel("dte_loa", "m", "dynamic transmission error delta_L along the line of action "
                "(includes the backlash: contact when dte_loa > backlash)"),
        Channel("dte_oloa", "m", "relative displacement delta_O off the line of action "
                "(the sliding direction)"),
        Channel("dte_loa_rate", "m/s", "rate of dte_loa, for phase portraits"),
        Channel("mesh_force", "N", "normal mesh force F_m (positive on the drive flank)"),
        Channel("friction_force", "N", "net sliding friction force F_f along the sliding "
                "direction, summed over the tooth pairs"),
        Channel("mesh_stiffness", "N/m", "instantaneous mesh stiffness k_m"),
        Channel("backlash", "m", "total backlash b_t = b0 + Delta_b cos(beta) + Delta_b_f"),
        Channel("fractal_backlash", "m", "fractal part Delta_b_f of the backlash"),
        Channel("contact_pairs", "1", "number of tooth pairs in the zone of action"),
        Channel("mu", "1", "friction coefficient, averaged along the contact lines"),
        Channel("drive_torque", "N*m", "torque the drive must supply to the pinion "
                "(mesh + friction + inertia)"),
        Channel("centre_distance", "m", "instantaneous centre distance d"),
        Channel("pressure_angle", "rad", "working transverse pressure angle a_n"),
        Channel("acc_x1", "m/s^2", "pinion acceleration, x"),
        Channel("acc_y1", "m/s^2", "pinion acceleration, y"),
        Channel("acc_z1", "m/s^2", "pinion acceleration, z (axial)"),
        Channel("acc_x2", "m/s^2", "gear acceleration, x"),
        Channel("acc_y2", "m/s^2", "gear acceleration, y"),
        Channel("acc_z2", "m/s^2", "gear acceleration, z (axial)"),
        Channel("acc_theta2", "rad/s^2", "gear angular acceleration (clockwise positive)"),
        Channel("angle_pinion", "rad", "pinion rotation angle theta1, unwrapped (0 at t = 0)"),
        Channel("angle_gear", "rad", "gear rotation angle theta2 = theta1 Z1/Z2 + u2/R2b, "
                "unwrapped, clockwise positive"),
        Channel("speed_pinion", "rad/s", "pinion angular speed"),
        Channel("speed_gear", "rad/s", "gear angular speed (clockwise positive)"),
        Channel("tooth_pinion", "1", "index of the pinion tooth in the pair that entered the "
                "zone of action first of those in contact (tooth 0 enters at t = 0); -1 "
                "when no pair is in contact"),
        Channel("tooth_gear", "1", "index of the gear tooth in that pair (gear tooth 0 meets "
                "pinion tooth 0 at t = 0); -1 when no pair is in contact"),
    ]
}

# the model's output slots: every channel but the time column, in this order
OUTPUTS: tuple[str, ...] = tuple(CHANNELS)[1:]

# The ground truth of a chunk (the condition topic, the npz's condition table): channel
# name -> the parameter whose value in force it carries: the operating point, the
# roughness and every live fault key (so nothing that can change while a run goes on is
# left out). Units and meanings are the schema's.
def _condition_keys() -> dict[str, str]:
    from gear_vib_node.config.params import SCHEMA

    keys = {"speed_rpm": "operating.speed_rpm", "pinion_torque": "operating.pinion_torque",
            "ra_um": "surface.ra_um"}
    keys.update({k.removeprefix("fault."): k for k, p in SCHEMA.items()
                 if k.startswith("fault.") and p.live})
    return keys


CONDITION_KEYS: dict[str, str] = _condition_keys()


def _condition_channels() -> dict[str, Channel]:
    from gear_vib_node.config.params import SCHEMA

    out = {"t": CHANNELS["t"]}
    for name, key in CONDITION_KEYS.items():
        spec = SCHEMA[key]
        out[name] = Channel(name, "1" if spec.unit in ("-", "") else spec.unit,
                            f"{key} in force: {spec.description}")
    return out


CONDITION: dict[str, Channel] = _condition_channels()


def condition_row(params, t: float, in_force: dict[str, float] | None = None
                  ) -> list[float]:
    """The condition channels (t first) at t (s) under params; ``in_force`` overrides
    channels whose value in force differs from the key's (the speed and torque in the
    middle of a ramp)."""
    over = in_force or {}
    return [t] + [float(over.get(name, params[key])) for name, key in CONDITION_KEYS.items()]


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
    from gear_vib_node.config.params import SENSOR_PLACES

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
