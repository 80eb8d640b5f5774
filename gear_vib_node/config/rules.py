"""The cross-key rules: what holds between keys that single-key ranges cannot state.

They hold for a resolved parameter set, not for each layer of it: a file may set a fault
whose stiffness model comes from the command line. The fault kinds' own rules are theirs
(``model.faults.validate``)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from gear_vib_node.config.keys.measurement import HOUSING_LISTS, SENSOR_LISTS
from gear_vib_node.contract.channels import sensor_columns
from gear_vib_node.contract.topics import load_topics, waveform_choices
from gear_vib_node.errors import ParamError, shorten
from gear_vib_node.model import faults
from gear_vib_node.model.bearing_table import bearing_of
from gear_vib_node.model.damage import GEARS

MAX_FRACTAL_WAVES = 200  # waves per mesh cycle the solver must still resolve
MAX_SPEED_HARMONICS = 8

Values = Mapping[str, Any]


def check(v: Values) -> None:
    """Raise ParamError naming the key, its value and what is allowed, for the first rule
    ``v`` breaks."""
    _check_ordered_pairs(v)
    check_record_topics(v["record.topics"])
    faults.validate(v)
    _check_bearings(v)
    _check_measurement(v)
    _check_view(v)
    if 0.0 < v["node.status_period_s"] < 0.1:
        raise ParamError(f"node.status_period_s: {v['node.status_period_s']:g} s is out of "
                         "range; allowed 0 (no status line) or [0.1, 3600] s")
    _check_speed_fluctuation(v)


def _check_bearings(v: Values) -> None:
    """With the ball supports: each bearing's ball set is possible, and a defect is
    narrower than its balls."""
    if v["supports.bearing_model"] != "ball":
        return
    balls = {body: bearing_of(v, body).ball_mm for body in GEARS}
    width = v["fault.bearing_defect_mm"]
    ball = balls[v["fault.bearing_shaft"]]
    if v["fault.bearing_location"] != "none" and width >= ball:
        raise ParamError(
            f"fault.bearing_defect_mm: {width:g} mm is as wide as the "
            f"{v['fault.bearing_shaft']}'s balls ({ball:g} mm): the ball would fall in; "
            f"allowed [0, {ball:g}) mm")


def _check_ordered_pairs(v: Values) -> None:
    """Lower ends below upper ends: the friction band, the fractal's scales."""
    if v["friction.mu_min"] > v["friction.mu_max"]:
        raise ParamError(
            f"friction.mu_min: {v['friction.mu_min']:g} exceeds friction.mu_max "
            f"{v['friction.mu_max']:g}; allowed [0, friction.mu_max]"
        )
    if v["surface.fractal_n_low"] > v["surface.fractal_n_high"]:
        raise ParamError(
            f"surface.fractal_n_low: {v['surface.fractal_n_low']} exceeds "
            f"surface.fractal_n_high {v['surface.fractal_n_high']}; allowed [0, n_high]"
        )
    top = math.floor(v["surface.fractal_ns"] * v["surface.fractal_gamma"]
                     ** v["surface.fractal_n_high"] + 0.5)
    if top > MAX_FRACTAL_WAVES:
        raise ParamError(
            f"surface.fractal_n_high: {v['surface.fractal_n_high']} gives {top} waves per "
            f"mesh cycle (N_s*gamma^n_h); allowed at most {MAX_FRACTAL_WAVES}, since the "
            "solver must resolve the highest wave"
        )


def _check_speed_fluctuation(v: Values) -> None:
    """A few harmonics, a frequency when there are any, and a pinion that keeps turning."""
    n_amp = len(v["operating.speed_fluctuation_amplitudes"])
    if n_amp > MAX_SPEED_HARMONICS:
        raise ParamError(
            f"operating.speed_fluctuation_amplitudes: {n_amp} harmonics given; allowed at "
            f"most {MAX_SPEED_HARMONICS}"
        )
    if n_amp and v["operating.speed_fluctuation_hz"] <= 0.0:
        raise ParamError(
            "operating.speed_fluctuation_hz: 0 Hz with non-empty amplitudes; allowed "
            "(0, 1e+05] Hz when amplitudes are given"
        )
    if sum(v["operating.speed_fluctuation_amplitudes"]) >= 1.0:
        raise ParamError(
            "operating.speed_fluctuation_amplitudes: the amplitudes sum to "
            f"{sum(v['operating.speed_fluctuation_amplitudes']):g}; allowed below 1, "
            "or the pinion would turn backwards"
        )


def check_record_topics(topics: list[str]) -> None:
    """Every entry names a topic of msgs_doc (relative, or absolute ending in its name)."""
    names = [n.lstrip("/") for n in load_topics()] + ["waveform"]
    for t in topics:
        if "waveform/" in t and len(t.strip("/").split("/")) >= 3:
            continue  # one waveform topic: waveform/<topic>/<channel>
        if t.strip("/").rsplit("/", 1)[-1] not in names:
            raise ParamError(f"record.topics: {shorten(t)} is not a topic; allowed: "
                             f"{', '.join(load_topics())} (or absolute names ending in one)")


def _check_measurement(v: Values) -> None:
    """Per-sensor lists fit the sensors; the housing's lists fit each other."""
    places = v["sensor.locations"]
    twice = sorted({p for p in places if places.count(p) > 1})
    if twice:
        raise ParamError(f"sensor.locations: {', '.join(twice)} given twice; each sensor "
                         "needs its own place")
    for key in SENSOR_LISTS:
        if len(v[key]) not in (1, len(places)) and places:
            raise ParamError(f"{key}: {len(v[key])} values for {len(places)} sensors; "
                             f"allowed one value, or one per entry of sensor.locations")
    sizes = {key: len(v[key]) for key in HOUSING_LISTS}
    if len(set(sizes.values())) != 1 or not sizes["housing.mode_hz"]:
        raise ParamError("housing.mode_hz, housing.mode_damping, housing.mode_gain: "
                         f"{', '.join(str(n) for n in sizes.values())} values; allowed one "
                         "value per mode in each, at least one mode")


def _check_view(v: Values) -> None:
    """Waveforms name a channel of a stream, the sensor or the spectrum; the audio a
    sensor column in m/s^2."""
    columns = sensor_columns(v["sensor.locations"], v["sensor.output"])
    allowed = waveform_choices(columns)
    for entry in v["view.waveforms"]:
        if entry not in allowed:
            raise ParamError(f"view.waveforms: {shorten(entry)} is not a topic.channel; "
                             f"allowed e.g. {', '.join(allowed[:3])}, "
                             f"{', '.join(a for a in allowed if a.startswith('sensor.'))}"
                             " (gear-vib topics lists every channel)")
    if len(set(v["view.waveforms"])) != len(v["view.waveforms"]):
        raise ParamError("view.waveforms: an entry is given twice")
    audio = v["view.audio"]
    fit = [c for c in columns if not c.endswith("_v")]
    if audio and audio not in fit:
        none = "(none: sensor.locations is empty or sensor.output is volts)"
        raise ParamError(f"view.audio: {shorten(audio)} is not a sensor column in m/s^2; "
                         f"allowed {', '.join(fit) or none}, or empty")
