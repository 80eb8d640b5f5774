"""The one parameter schema: keys, types, defaults, units, ranges, descriptions.

Every parameter is defined once, here. The same table drives CLI ``--set key=value``, YAML
parameter files (nested or the ROS ``/**: ros__parameters:`` form), validation, the
``gear-vib params`` listing and, later, ROS ``declare_parameter`` descriptors.

Values are SI unless the key's suffix says otherwise (``_mm``, ``_deg``, ``_um``, ``_rpm``,
``_cp``, ``_kgmm2``). Geometry keys keep the units gear tables are written in, because that
is how users copy them from drawings; the model converts once, in ``model.geometry``.
"""

from __future__ import annotations

import difflib
import json
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from gear_vib_node.errors import ParamError, shorten

__all__ = [
    "SCHEMA",
    "Param",
    "ParamError",
    "Params",
    "flatten",
    "load_yaml",
    "parse_assignment",
    "shorten",
]


@dataclass(frozen=True)
class Param:
    """One schema entry.

    ``lo``/``hi`` bound the value (or every element of a list); ``lo_open``/``hi_open``
    make a bound exclusive. ``choices`` restricts strings. ``live`` marks keys that may
    change while the node streams (ROS read-only is ``not live``).
    """

    key: str
    type: str  # "float" | "int" | "bool" | "str" | "float_list" | "str_list"
    default: Any
    unit: str
    description: str
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    choices: tuple[str, ...] = ()
    live: bool = False
    why: str = ""  # the reason for the range, appended to range errors

    def range_text(self) -> str:
        """The allowed range in interval notation, e.g. ``(1, 2)`` or ``[0, 1.154) um``."""
        if self.choices:
            return "one of " + ", ".join(self.choices)
        if self.type == "bool":
            return "true or false"
        if self.lo is None and self.hi is None:
            return "any"
        left = "(" if self.lo_open or self.lo is None else "["
        right = ")" if self.hi_open or self.hi is None else "]"
        lo = "-inf" if self.lo is None else self.fmt(self.lo)
        hi = "inf" if self.hi is None else self.fmt(self.hi)
        text = f"{left}{lo}, {hi}{right}"
        return f"{text} {self.unit}" if self.unit not in ("", "-") else text

    def fmt(self, x: float) -> str:
        """A bound or value as text: integers as integers, floats in %g."""
        if self.type == "int" and float(x).is_integer():
            return str(int(x))
        return f"{x:g}"

    def coerce(self, value: Any) -> Any:
        """Convert ``value`` (a YAML scalar, a string from ``--set``) to this key's type."""
        try:
            return _COERCE[self.type](value)
        except (TypeError, ValueError, OverflowError) as exc:
            raise ParamError(
                f"{self.key}: {shorten(value)} is not a valid {self.type}"
                f" (expected {self.type}, range {self.range_text()})"
            ) from exc

    def check(self, value: Any) -> None:
        """Raise ParamError unless the (already coerced) value lies in range."""
        if self.type == "str_list":
            self._check_strings(value)
            return
        if self.choices and value not in self.choices:
            raise ParamError(f"{self.key}: {shorten(value)} is not allowed; "
                             f"{self.range_text()}")
        values = value if self.type == "float_list" else [value]
        if self.type in ("bool", "str"):
            return
        if self.type == "float_list" and len(values) > MAX_LIST:
            raise ParamError(f"{self.key}: {len(values)} values; allowed at most {MAX_LIST}")
        for v in values:
            if not math.isfinite(v):
                raise ParamError(f"{self.key}: {v!r} is not finite; allowed {self.range_text()}")
            low_bad = self.lo is not None and (v <= self.lo if self.lo_open else v < self.lo)
            high_bad = self.hi is not None and (v >= self.hi if self.hi_open else v > self.hi)
            if low_bad or high_bad:
                unit = "" if self.unit in ("", "-") else f" {self.unit}"
                reason = f" ({self.why})" if self.why else ""
                raise ParamError(f"{self.key}: {self.fmt(v)}{unit} is out of range; allowed "
                                 f"{self.range_text()}{reason}")

    def _check_strings(self, values: list[str]) -> None:
        if len(values) > MAX_LIST:
            raise ParamError(f"{self.key}: {len(values)} values; allowed at most {MAX_LIST}")
        for v in values:
            if self.choices and v not in self.choices:
                raise ParamError(f"{self.key}: {shorten(v)} is not allowed; "
                                 f"{self.range_text()}")


MAX_LIST = 64  # elements of a list parameter


def _to_bool(v: Any) -> bool:
    if isinstance(v, bool):
        return v
    if isinstance(v, str) and v.strip().lower() in ("true", "1", "yes", "on"):
        return True
    if isinstance(v, str) and v.strip().lower() in ("false", "0", "no", "off"):
        return False
    raise ValueError(v)


MAX_NUMBER_CHARS = 100  # a number written with more characters is no parameter value


def _to_float(v: Any) -> float:
    if isinstance(v, bool) or (isinstance(v, str) and len(v) > MAX_NUMBER_CHARS):
        raise ValueError(v)
    if isinstance(v, int) and abs(v) > 1 << 1023:
        raise OverflowError(v)
    return float(v)


def _to_int(v: Any) -> int:
    f = _to_float(v)
    if not f.is_integer():
        raise ValueError(v)
    return int(f)


def _to_str(v: Any) -> str:
    if not isinstance(v, str):
        raise ValueError(v)
    return v


def _as_list(v: Any) -> list:
    """A list value from a list, a scalar, or text (``--set k=[1, 2]``, ``k=a,b``)."""
    if isinstance(v, str):
        text = v.strip()
        if not text:
            return []
        if text.startswith("["):
            from gear_vib_node.schema.yaml_input import parse

            try:
                v = parse(text, "list value")
            except ParamError as exc:
                raise ValueError(v) from exc
        else:
            v = [x.strip() for x in text.split(",")] if "," in text else [text]
    if not isinstance(v, (list, tuple)):
        v = [v]
    return list(v)


def _to_float_list(v: Any) -> list[float]:
    return [_to_float(x) for x in _as_list(v)]


def _to_str_list(v: Any) -> list[str]:
    return [_to_str(x) for x in _as_list(v)]


_COERCE = {
    "float": _to_float,
    "int": _to_int,
    "bool": _to_bool,
    "str": _to_str,
    "float_list": _to_float_list,
    "str_list": _to_str_list,
}


def _p(key: str, type_: str, default: Any, unit: str, description: str, **kw: Any) -> Param:
    return Param(key, type_, default, unit, description, **kw)


COMPRESSION_NAMES = ("zstd", "lz4", "none")  # MCAP chunk compressions (recording.writer)

# Streams are sensor data: the newest sample matters, a slow subscriber must not stall the
# node, so best effort. Spectra and diagnostics are few and each one matters: reliable.
QOS_DEFAULTS = {
    "dte": ("best_effort", 10),
    "mesh_force": ("best_effort", 10),
    "friction_force": ("best_effort", 10),
    "acceleration": ("best_effort", 10),
    "rotation": ("best_effort", 10),
    "tacho": ("best_effort", 10),
    "tacho_pulses": ("reliable", 10),
    "sensor": ("best_effort", 10),
    "condition": ("reliable", 10),
    "spectrum": ("reliable", 5),
    "summary": ("reliable", 10),
    "waveform": ("best_effort", 10),
    "audio": ("reliable", 10),  # recorded only: the QoS in the MCAP's channel metadata
    "diagnostics": ("reliable", 10),
}


def _qos_params() -> list[Param]:
    out = []
    for topic, (reliability, depth) in QOS_DEFAULTS.items():
        out.append(_p(f"qos.{topic}.reliability", "str", reliability, "-",
                      f"QoS reliability of the {topic} topic.",
                      choices=("reliable", "best_effort")))
        out.append(_p(f"qos.{topic}.depth", "int", depth, "messages",
                      f"QoS history depth (keep last) of the {topic} topic.", lo=1, hi=10000))
    return out


GEARS = ("pinion", "gear")



SENSOR_LOCATIONS = ("pinion_bearing", "gear_bearing", "pinion", "gear")
SENSOR_PLACES = tuple(f"{loc}.{axis}" for loc in SENSOR_LOCATIONS for axis in "xyz")
# per-sensor keys: one value for every sensor, or one per entry of sensor.locations
SENSOR_LISTS = ("sensor.sensitivity_mv_per_g", "sensor.range_g",
                "sensor.mounted_resonance_hz", "sensor.highpass_hz",
                "sensor.noise_ug_per_rthz")
HOUSING_LISTS = ("housing.mode_hz", "housing.mode_damping", "housing.mode_gain")


def _measurement_params() -> list[Param]:
    """The measurement chain (measurement/, docs/MEASUREMENT.md): housing, sensors, DAQ.
    None of it reaches the model; none of it is live (a sensor is not rewired while it
    records)."""
    each = " One value for every sensor, or one per entry of sensor.locations."
    return [
        _p("sensor.locations", "str_list", ["pinion_bearing.y", "gear_bearing.y"], "-",
           "Accelerometers, as location.direction: on a bearing of the housing "
           "(pinion_bearing, gear_bearing: driven through the housing's modes) or on a "
           "body (pinion, gear: its acceleration, as the acc_ channels); direction x, y or "
           "z. Empty: no sensor topic.", choices=SENSOR_PLACES),
        _p("sensor.decimation", "int", 2, "-",
           "The chain runs at output.sample_rate_hz and the DAQ keeps every D-th sample "
           "after its anti-alias filter: the sensor rate is output.sample_rate_hz / D "
           "(25.6 kHz at the defaults; 51.2 kHz: output.sample_rate_hz 102400).", lo=2,
           hi=64),
        _p("sensor.output", "str", "acceleration", "-",
           "What the sensor topic carries per sensor: acceleration (m/s^2, from the ADC's "
           "codes), volts (the ADC's input), or both.",
           choices=("acceleration", "volts", "both")),
        _p("sensor.sensitivity_mv_per_g", "float_list", [100.0], "mV/g",
           "Sensitivity of the accelerometer (g = 9.80665 m/s^2)." + each, lo=0.0, hi=1e5,
           lo_open=True),
        _p("sensor.range_g", "float_list", [50.0], "g",
           "Measuring range: the sensor's output saturates beyond +-range (the samples are "
           "counted as clipped)." + each, lo=0.0, hi=1e5, lo_open=True),
        _p("sensor.mounted_resonance_hz", "float_list", [28000.0], "Hz",
           "Mounted resonance of the accelerometer (a second-order low-pass, damping ratio "
           "0.03; stud mounts 20-35 kHz, magnets 5-12 kHz); 0 = an ideal sensor." + each,
           lo=0.0, hi=1e6),
        _p("sensor.highpass_hz", "float_list", [0.5], "Hz",
           "Corner of the IEPE coupling high-pass (first order); 0 = DC coupled." + each,
           lo=0.0, hi=1000.0),
        _p("sensor.noise_ug_per_rthz", "float_list", [5.0], "ug/sqrt(Hz)",
           "Noise density of the sensor, referred to acceleration, white (one-sided)."
           + each, lo=0.0, hi=1e6),
        _p("sensor.seed", "int", 0, "-",
           "Seed of the sensors' noise (a counter-based draw per sensor and block of "
           "samples: the same however the run is cut; two sensors never share a stream).",
           lo=0, hi=2**31 - 1),
        _p("housing.mode_hz", "float_list", [1450.0, 3300.0, 6800.0], "Hz",
           "Frequencies of the housing's modes (a small gearbox casing: a panel mode, a "
           "shell mode and a bearing-seat mode).", lo=0.0, hi=1e6, lo_open=True),
        _p("housing.mode_damping", "float_list", [0.03, 0.02, 0.025], "-",
           "Damping ratio of each mode, in the order of housing.mode_hz.", lo=0.0, hi=1.0,
           lo_open=True, hi_open=True),
        _p("housing.mode_gain", "float_list", [2.0, 5.0, 3.0], "(m/s^2)/N",
           "Accelerance of each mode alone at its frequency (bearing force to housing "
           "acceleration), in the order of housing.mode_hz.", lo=0.0, hi=1e4, lo_open=True),
        _p("housing.coupling", "float", 0.3, "-",
           "Share of the other bearing's force that reaches a sensor on a bearing through "
           "the casing.", lo=0.0, hi=1.0),
        _p("daq.bits", "int", 24, "-", "Resolution of the DAQ's ADC.", lo=8, hi=32),
        _p("daq.full_scale_range_v", "float", 10.0, "V",
           "Input range of the ADC, from -range/2 to +range/2 (one code: range / 2^bits); "
           "beyond it the codes clip (counted).", lo=0.0, hi=1000.0, lo_open=True),
    ]

def _fault_params() -> list[Param]:
    """The fault keys (model/faults.py, docs/FAULTS.md): every severity's zero is the
    healthy gear; severities are live. Tooth faults need the potential-energy stiffness."""
    def where(kind: str) -> list[Param]:
        return [_p(f"fault.{kind}_gear", "str", "pinion", "-",
                   f"Which gear carries the {kind.replace('_', ' ')}.", choices=GEARS),
                _p(f"fault.{kind}_tooth", "int", 0, "-",
                   f"Index of the tooth with the {kind.replace('_', ' ')} (tooth 0 enters the "
                   "mesh at t = 0; below the gear's number of teeth).", lo=0, hi=999)]

    def runout(gear: str) -> list[Param]:
        name = gear.capitalize()
        return [_p(f"fault.{gear}_eccentricity_um", "float", 0.0, "um",
                   f"{name} run-out: eccentricity of its pitch circle about its shaft. With "
                   "the other gear's, below what closes the backlash (a clear refusal names "
                   "the limit: 177 um for Table 2; model.kind present).", lo=0.0, hi=500.0,
                   live=True),
                _p(f"fault.{gear}_eccentricity_phase_deg", "float", 0.0, "deg",
                   f"{name} run-out: angle of the eccentricity from the {gear}'s tooth 0.",
                   lo=-360.0, hi=360.0)]

    return [
        _p("fault.crack_depth_mm", "float", 0.0, "mm",
           "Root crack: depth q along the crack at its deepest (the face end w = 0); 0 = "
           "no crack. It must end inside the tooth: a deeper one is refused with the "
           "largest depth for the geometry and angle (5.5 mm on the Table 2 pinion at "
           "45 deg).", lo=0.0, hi=20.0, live=True),
        _p("fault.crack_angle_deg", "float", 45.0, "deg",
           "Root crack: angle nu between the crack and the tooth's centreline; it starts at "
           "the fillet's 30 deg tangent point, so it must run steeper into the tooth.",
           lo=35.0, hi=85.0),
        _p("fault.crack_extent", "float", 1.0, "-",
           "Root crack: share of the face width it reaches from w = 0; its depth falls "
           "parabolically to zero there.", lo=0.0, hi=1.0, lo_open=True),
        *where("crack"),
        _p("fault.spall_depth_um", "float", 0.0, "um",
           "Spall: depth of the missing material; 0 = no spall.", lo=0.0, hi=500.0, live=True),
        _p("fault.spall_length_mm", "float", 1.0, "mm",
           "Spall: length along the profile (roll distance).", lo=0.0, hi=50.0,
           lo_open=True, live=True),
        _p("fault.spall_width", "float", 0.3, "-",
           "Spall: share of the face width, centred on the face.", lo=0.0, hi=1.0,
           lo_open=True, live=True),
        _p("fault.spall_position", "float", 0.5, "-",
           "Spall: centre along the active profile, 0 = its start (root side), 1 = tip.",
           lo=0.0, hi=1.0),
        *where("spall"),
        _p("fault.pitting_area", "float", 0.0, "-",
           "Pitting: share of the flank's active area covered by pits; 0 = no pitting.",
           lo=0.0, hi=0.5, live=True),
        _p("fault.pitting_depth_um", "float", 20.0, "um", "Pitting: depth of each pit.",
           lo=0.0, hi=500.0, lo_open=True, live=True),
        _p("fault.pitting_pit_mm", "float", 0.4, "mm", "Pitting: diameter of each pit.",
           lo=0.05, hi=5.0),
        _p("fault.pitting_teeth", "int", 1, "-",
           "Pitting: number of consecutive teeth pitted, from fault.pitting_tooth on (at "
           "most the gear's number of teeth).", lo=1, hi=1000),
        _p("fault.pitting_seed", "int", 0, "-",
           "Pitting: seed of the pits' layout (a counter-based draw per tooth).", lo=0,
           hi=2**31 - 1),
        *where("pitting"),
        _p("fault.tip_loss_mm", "float", 0.0, "mm",
           "Tooth breakage: radial height lost at the tip; 0 = intact.", lo=0.0, hi=20.0,
           live=True),
        _p("fault.missing_tooth", "bool", False, "-",
           "Tooth breakage: the tooth is gone (no contact at all).", live=True),
        *where("breakage"),
        _p("fault.wear_depth_um", "float", 0.0, "um",
           "Wear (Archard): largest profile deviation, at the ends of the active profile, on "
           "every tooth of fault.wear_gear; zero at the pitch point; 0 = unworn.", lo=0.0,
           hi=200.0, live=True),
        _p("fault.wear_gear", "str", "pinion", "-", "Which gear is worn.", choices=GEARS),
        *(p for gear in GEARS for p in runout(gear)),
    ]


# Defaults are the paper's Table 2 pair (preset mo2025_table2); presets.py documents every
# value the paper leaves out.
SCHEMA: dict[str, Param] = {
    p.key: p
    for p in [
        # --- operating point --------------------------------------------------------
        _p("operating.speed_rpm", "float", 1000.0, "rpm",
           "Mean pinion (driver) speed n1; the pinion rotation is prescribed.",
           lo=0.0, hi=30000.0, lo_open=True, live=True),
        _p("operating.pinion_torque", "float", 50.0, "N*m",
           "Nominal input torque T1 on the pinion. The gear carries the resisting load torque "
           "T2 = T1*Z2/Z1 (ideal ratio), constant in time.",
           lo=0.0, hi=1.0e5, live=True),
        _p("operating.speed_fluctuation_hz", "float", 0.0, "Hz",
           "Base frequency w/(2*pi) of the harmonic pinion speed fluctuation (Eq. 1); a drive's "
           "speed ripple lies at shaft and motor frequencies, well below 1 kHz.",
           lo=0.0, hi=1000.0),
        _p("operating.speed_fluctuation_amplitudes", "float_list", [], "-",
           "Relative amplitudes lambda_i of harmonics i=1,2,.. of the pinion speed; "
           "empty means constant speed.", lo=0.0, hi=0.5, hi_open=True),
        _p("operating.speed_ramp_rpm_per_s", "float", 0.0, "rpm/s",
           "A live (or scenario) speed change ramps at this rate, the angle the exact "
           "integral and the acceleration in the equations; 0 = a step.", lo=0.0,
           hi=1e6, live=True),
        _p("operating.torque_noise_nm", "float", 0.0, "N*m",
           "Random load: standard deviation of an Ornstein-Uhlenbeck fluctuation of the "
           "pinion torque (the gear's load carries it by the ratio); 0 = none. The same "
           "however the run is cut into chunks.", lo=0.0, hi=1e4),
        _p("operating.torque_noise_time_s", "float", 0.05, "s",
           "Random load: correlation time of the fluctuation (sampled every tenth of it, "
           "within 10 us .. 1 ms).", lo=1e-4, hi=100.0),
        _p("operating.torque_noise_seed", "int", 0, "-",
           "Random load: seed of its counter-based draw.", lo=0, hi=2**31 - 1),
        _p("operating.speed_fluctuation_phases", "float_list", [], "rad",
           "Phases phi_i of the speed harmonics; missing entries are 0.",
           lo=-100.0, hi=100.0),
        # --- gear geometry -----------------------------------------------------------
        _p("gear.teeth_pinion", "int", 23, "-", "Number of teeth Z1 of the pinion (driver).",
           lo=6, hi=400),
        _p("gear.teeth_gear", "int", 47, "-", "Number of teeth Z2 of the gear (driven).",
           lo=6, hi=1000),
        _p("gear.module_mm", "float", 2.5, "mm", "Normal module m_n.", lo=0.1, hi=100.0),
        _p("gear.helix_angle_deg", "float", 8.0, "deg",
           "Helix angle beta at the pitch circle (0 gives a spur pair).", lo=0.0, hi=45.0),
        _p("gear.pressure_angle_deg", "float", 20.0, "deg", "Normal pressure angle alpha_n.",
           lo=10.0, hi=35.0),
        _p("gear.face_width_mm", "float", 30.0, "mm", "Face width L (initial contact width).",
           lo=1.0, hi=1000.0, lo_open=False),
        _p("gear.addendum_factor", "float", 1.0, "-", "Addendum (tooth top height) factor h_a*.",
           lo=0.5, hi=1.5),
        _p("gear.dedendum_factor", "float", 1.25, "-",
           "Dedendum (root depth) factor h_f* of the generating rack: root radius r_f = "
           "r - h_f* m_n (potential-energy stiffness).", lo=1.0, hi=1.6),
        _p("gear.root_fillet_factor", "float", 0.38, "-",
           "Tip radius factor rho_f* of the generating rack (ISO 53 profile A: 0.38): the "
           "root fillet radius rho_f* m_n (potential-energy stiffness).", lo=0.0, hi=0.45),
        _p("gear.pinion_bore_mm", "float", 25.0, "mm",
           "Pinion bore (shaft) diameter: the inner radius of Sainsot's fillet foundation.",
           lo=1.0, hi=2000.0),
        _p("gear.gear_bore_mm", "float", 40.0, "mm",
           "Gear bore (shaft) diameter: the inner radius of Sainsot's fillet foundation.",
           lo=1.0, hi=4000.0),
        _p("gear.backlash_um", "float", 120.0, "um",
           "Nominal normal backlash 2*C_b; the model uses b0 = half of it per flank.",
           lo=0.0, hi=5000.0),
        _p("gear.centre_line_angle_deg", "float", 0.0, "deg",
           "Angle beta0 of the initial centre line (gear to pinion) from the x axis.",
           lo=-180.0, hi=180.0),
        # --- masses ------------------------------------------------------------------
        _p("mass.pinion_kg", "float", 0.78, "kg", "Pinion mass m1.", lo=0.0, hi=1e5,
           lo_open=True),
        _p("mass.gear_kg", "float", 3.28, "kg", "Gear mass m2.", lo=0.0, hi=1e5, lo_open=True),
        _p("mass.pinion_inertia_kgmm2", "float", 501.6, "kg*mm^2",
           "Pinion polar inertia J1 (used only for the drive torque report).",
           lo=0.0, hi=1e10, lo_open=True),
        _p("mass.gear_inertia_kgmm2", "float", 8748.0, "kg*mm^2", "Gear polar inertia J2.",
           lo=0.0, hi=1e10, lo_open=True),
        # --- supports ----------------------------------------------------------------
        _p("supports.bearing_stiffness", "float", 5.0e8, "N/m",
           "Radial bearing stiffness k_b (x and y), in series with the shaft.",
           lo=0.0, hi=1e13, lo_open=True),
        _p("supports.shaft_stiffness_xy", "float", 6.17e6, "N/m",
           "Lateral shaft stiffness k_j (x and y), in series with the bearing.",
           lo=0.0, hi=1e13, lo_open=True),
        _p("supports.axial_stiffness", "float", 5.0e8, "N/m", "Axial (z) support stiffness.",
           lo=0.0, hi=1e13, lo_open=True),
        _p("supports.damping_ratio", "float", 0.05, "-",
           "Support damping ratio xi_s; c = 2*xi_s*sqrt(m*k) per direction.", lo=0.0, hi=2.0),
        # --- mesh --------------------------------------------------------------------
        _p("mesh.damping_ratio", "float", 0.025, "-",
           "Mesh damping ratio xi_m; c_m = 2*xi_m*sqrt(k_mean*J2/R2b^2).", lo=0.0, hi=2.0),
        _p("mesh.stiffness_model", "str", "contact_lines", "-",
           "contact_lines: time-varying, from the contact-line length scaled to ISO 6336-1; "
           "potential_energy: tooth-resolved, from the bending, shear, axial, fillet-"
           "foundation and Hertz energies of each tooth pair; mean: the contact-line "
           "model's cycle mean (a time-invariant mesh, for linear checks).",
           choices=("contact_lines", "potential_energy", "mean")),
        _p("mesh.face_slices", "int", 20, "-",
           "Face-width slices of the potential-energy stiffness: each slice is a spur "
           "section with its own tables where a tooth varies across the face (faults); a "
           "healthy pair's slices are alike and are integrated exactly.", lo=20, hi=400),
        _p("material.pinion_youngs_modulus_gpa", "float", 206.0, "GPa",
           "Young's modulus E1 of the pinion (potential-energy stiffness).", lo=1.0,
           hi=1000.0),
        _p("material.gear_youngs_modulus_gpa", "float", 206.0, "GPa",
           "Young's modulus E2 of the gear (potential-energy stiffness).", lo=1.0, hi=1000.0),
        _p("material.pinion_poisson_ratio", "float", 0.3, "-",
           "Poisson's ratio nu1 of the pinion (potential-energy stiffness).", lo=0.0,
           hi=0.5, hi_open=True),
        _p("material.gear_poisson_ratio", "float", 0.3, "-",
           "Poisson's ratio nu2 of the gear (potential-energy stiffness).", lo=0.0, hi=0.5,
           hi_open=True),
        _p("mesh.iso_cm", "float", 0.8, "-", "ISO 6336-1 theoretical-to-real factor C_M.",
           lo=0.1, hi=2.0),
        _p("mesh.iso_cr", "float", 1.0, "-", "ISO 6336-1 gear blank factor C_R (1 = solid).",
           lo=0.1, hi=2.0),
        _p("mesh.iso_cb", "float", 0.975, "-", "ISO 6336-1 basic rack factor C_B.",
           lo=0.1, hi=2.0),
        # --- surface / fractal backlash ----------------------------------------------
        _p("surface.ra_um", "float", 0.1, "um",
           "Arithmetic mean roughness Ra. Benedict-Kelley needs S = 1.1*Ra < 1.27 um.",
           lo=0.0, hi=1.27 / 1.1, hi_open=True, live=True,
           why="Benedict-Kelley friction needs S = 1.1*Ra below 1.27 um"),
        _p("surface.fractal_dimension", "float", 1.1, "-",
           "Weierstrass-Mandelbrot fractal dimension D.", lo=1.0, hi=2.0, lo_open=True,
           hi_open=True, live=True),
        _p("surface.fractal_gamma", "float", 1.5, "-",
           "W-M frequency ratio gamma (> 1).", lo=1.0, hi=4.0, lo_open=True),
        _p("surface.fractal_n_low", "int", 0, "-", "Lowest W-M index n_l.", lo=0, hi=30),
        _p("surface.fractal_n_high", "int", 6, "-",
           "Highest W-M index n_h; the top wave count round(N_s*gamma^n_h) per mesh cycle "
           "bounds the solver's work.", lo=0, hi=40),
        _p("surface.fractal_ns", "float", 2.0, "-",
           "W-M base wave count N_s per mesh cycle.", lo=0.0, hi=100.0, lo_open=True),
        # --- friction -----------------------------------------------------------------
        _p("friction.viscosity_cp", "float", 10.0, "cP",
           "Dynamic oil viscosity nu0 in the Benedict-Kelley formula.", lo=0.0, hi=1e4,
           lo_open=True),
        _p("friction.min_sliding_speed", "float", 0.02, "m/s",
           "Floor on |V_s| inside the Benedict-Kelley logarithm (pitch-point regularisation).",
           lo=0.0, hi=10.0, lo_open=True),
        _p("friction.sign_speed", "float", 0.005, "m/s",
           "Width v_eps of the smoothed sign tanh(V_s/v_eps) of the friction force.",
           lo=0.0, hi=10.0, lo_open=True),
        _p("friction.mu_min", "float", 0.0, "-", "Lower clamp on the friction coefficient.",
           lo=0.0, hi=1.0),
        _p("friction.mu_max", "float", 0.2, "-", "Upper clamp on the friction coefficient.",
           lo=0.0, hi=1.0),
        *_fault_params(),
        *_measurement_params(),
        # --- scenario and tachometer ------------------------------------------------
        _p("scenario.file", "str", "", "-",
           "A scenario (YAML timeline of live changes at simulated times, scenario.py, "
           "README); empty = none. --scenario F sets it."),
        _p("scenario.ramp_steps", "int", 20, "-",
           "A scenario ramp of a key other than the speed and the torque (which ramp "
           "exactly) goes in this many equal steps.", lo=1, hi=1000),
        _p("tacho.pulses_per_rev", "int", 1, "-",
           "Tachometer pulses per revolution: 1 is a keyphasor, more an encoder.", lo=1,
           hi=10000),
        _p("tacho.shafts", "str", "pinion", "-",
           "Which shafts carry a tachometer.", choices=("pinion", "gear", "both")),
        _p("tacho.duty", "float", 0.5, "-",
           "Share of each pulse period the signal is high.", lo=0.0, hi=1.0, lo_open=True,
           hi_open=True),
        _p("tacho.high_v", "float", 5.0, "V", "The high level (TTL: 5 V); low is 0 V.",
           lo=0.1, hi=50.0),
        _p("tacho.angle_deg", "float", 0.0, "deg",
           "Where on each shaft the first pulse rises, from its tooth 0.", lo=-360.0,
           hi=360.0),
        # --- model switches ---------------------------------------------------------
        _p("model.kind", "str", "present", "-",
           "present: time-varying centre distance, pressure angle, backlash and contact "
           "geometry; traditional: all of them fixed at nominal (the paper's Ref. [29]).",
           choices=("present", "traditional")),
        _p("model.friction", "bool", True, "-", "Sliding friction on the tooth flanks.",
           live=True),
        _p("model.fractal", "bool", True, "-", "Fractal (W-M) backlash from roughness.",
           live=True),
        _p("model.gravity", "bool", True, "-", "Gravity along -y on both gears."),
        # --- solver -------------------------------------------------------------------
        _p("solver.rtol", "float", 1e-5, "-", "Relative tolerance of the adaptive RK.",
           lo=1e-13, hi=1e-2),
        _p("solver.atol", "float", 1e-9, "m",
           "Absolute tolerance on displacements (velocities are scaled by the mesh "
           "angular frequency).", lo=1e-16, hi=1e-4),
        _p("solver.max_step_s", "float", 1e-4, "s",
           "Largest step the solver may take (at least 1 us: smaller caps only cost time; "
           "the error control shortens steps where needed).", lo=1e-6, hi=1.0),
        _p("solver.steady_state", "bool", False, "-",
           "Before output, run until two consecutive mesh cycles of dte_loa differ by less "
           "than solver.steady_tol_m (the paper's criterion).", ),
        _p("solver.steady_tol_m", "float", 1e-8, "m", "Steady-state tolerance on dte_loa.",
           lo=0.0, hi=1e-3, lo_open=True),
        _p("solver.steady_max_s", "float", 10.0, "s",
           "Give up on steady state after this much simulated time.", lo=0.0, hi=600.0,
           lo_open=True),
        # --- output / pacing ----------------------------------------------------------
        _p("output.sample_rate_hz", "float", 51200.0, "Hz",
           "Uniform output sample rate fs; every sample is one evaluation of the model, so "
           "the cost grows with it. Below twice the mesh frequency the output aliases it "
           "(a warning says so).", lo=1.0, hi=1e6),
        _p("output.chunk_s", "float", 0.05, "s",
           "Simulated time per chunk (one message per topic); at least 1 ms, since every "
           "chunk costs a message on every topic.", lo=1e-3, hi=60.0),
        _p("realtime.factor", "float", 1.0, "-",
           "Pacing of the node: 1 = wall-clock, k = k times faster, 0 = as fast as possible. "
           "A factor beyond what the machine computes streams as fast as possible, and "
           "/diagnostics says so.", lo=0.0, hi=1e3, live=True),
        # --- node -----------------------------------------------------------------------
        _p("node.queue_chunks", "int", 2, "-",
           "Chunks the node computes ahead of their publication time.", lo=1, hi=64),
        _p("node.publish_clock", "bool", False, "-",
           "Publish /clock with the simulation time of each chunk."),
        _p("node.status_period_s", "float", 5.0, "s",
           "Period of the node's status line on stderr (0 = none, else at least 0.1 s).",
           lo=0.0, hi=3600.0),
        _p("diagnostics.period_s", "float", 1.0, "s", "Period of /diagnostics.",
           lo=0.05, hi=3600.0),
        _p("spectrum.length", "int", 8192, "samples",
           "Samples per spectrum window (resolution fs/length; 6.25 Hz at the defaults).",
           lo=64, hi=1 << 22),
        _p("spectrum.every_chunks", "int", 4, "chunks",
           "Publish a spectrum every this many chunks (0.2 s at the defaults).", lo=1,
           hi=10000),
        # --- viewing (Foxglove, PlotJuggler; viewing.py, README) -----------------------
        _p("view.summary", "bool", True, "-",
           "Publish the summary topic: per chunk and channel RMS, peak, peak-to-peak, crest "
           "factor and kurtosis, for plotting trends over time (1.7 kB a chunk)."),
        _p("view.waveforms", "str_list", [], "-",
           "Channels to publish as waveforms, each on its own topic waveform/<topic>/"
           "<channel> holding one chunk's samples of that channel alone (Foxglove's "
           "array-index plot), e.g. sensor.pinion_bearing_y,dte.dte_loa,spectrum.acc_y1; "
           "empty publishes none."),
        _p("view.audio", "str", "", "-",
           "A sensor column (e.g. pinion_bearing_y) to record as foxglove_msgs/RawAudio "
           "(pcm-s16, mono, at the sensor rate) on the topic audio, so that Foxglove's "
           "Audio panel plays it; empty records none. Recorded only: the type is not "
           "installed for ROS here, so it is not published on ROS."),
        _p("view.audio_full_scale_ms2", "float", 10.0, "m/s^2",
           "Acceleration of the audio's full scale (int16 32767); louder samples clip.",
           lo=1e-6, hi=1e6),
        # --- recording ---------------------------------------------------------------
        _p("record.enabled", "bool", False, "-", "Record every topic to MCAP (the node)."),
        _p("record.path", "str", "recordings", "-",
           "Where to record: a directory gets one rosbag2-style bag per run, named "
           "gear_vib_<UTC start>; a path ending in .mcap is one file."),
        _p("record.compression", "str", "zstd", "-", "MCAP chunk compression.",
           choices=COMPRESSION_NAMES),
        _p("record.zstd_level", "int", -5, "-",
           "zstd level. Simulated doubles compress little (1.25x against none at -5 with "
           "the default topics), and the fastest level costs the node least CPU. At the "
           "negative levels zstd's hash table is cut to 1024 entries, which stay in the CPU "
           "cache: at -5 the recorder takes 18 % less CPU for files 2.5 % larger.",
           lo=-7, hi=22),
        _p("record.compress_min_saving", "float", 0.1, "-",
           "Compress where it pays: a topic whose messages the compression shrinks by less "
           "than this fraction of their bytes is recorded in uncompressed chunks (a trial "
           "on one message in 64 decides). Compressing costs 0.6-1.2 ms of CPU per MB; "
           "the DTE, accelerations and spectrum save 7 % of theirs. 0 compresses every "
           "chunk.", lo=0.0, hi=1.0),
        _p("record.chunk_size", "int", 256 * 1024, "bytes",
           "Uncompressed MCAP chunk size; a hard kill loses at most the chunk in progress. "
           "Chunks that fit the CPU cache make recording cheap: 256 KiB costs the node at "
           "factor 0 half the throughput 4 MiB does.", lo=4096, hi=1 << 30),
        _p("record.split_size_mb", "float", 500.0, "MB",
           "Start a new file once the messages in the current one reach this size, before "
           "compression (0 = never). Splitting also keeps memory flat: the writer holds an "
           "index entry per MCAP chunk of the current file until the file ends.",
           lo=0.0, hi=1e6),
        _p("record.split_duration_s", "float", 0.0, "s",
           "Start a new file after this much simulated time (0 = never).", lo=0.0, hi=1e7),
        _p("record.topics", "str_list", [], "-",
           "Topics to record, by their msgs_doc names (dte, acceleration, /diagnostics, ...) "
           "or absolute; empty records every topic, and the condition topic (the ground "
           "truth) is always recorded. E.g. --set record.topics=acceleration,/diagnostics."),
        _p("record.min_free_mb", "float", 500.0, "MB",
           "Free-disk guard: recording stops cleanly (the files finished, the reason in "
           "/diagnostics) once less than this is free on the recording's disk; a run that "
           "starts below it does not record (0 = no guard).", lo=0.0, hi=1e7),
        *_qos_params(),
    ]
}


def flatten(tree: Mapping[str, Any], prefix: str = "", strict: bool = False
            ) -> dict[str, Any]:
    """Nested mapping -> dotted keys. Lists are values, not subtrees.

    ``strict``: a key reached twice (``a: {b: 1}`` beside ``a.b: 2``) is a ParamError, and
    keys must be text.
    """
    flat: dict[str, Any] = {}
    for k, v in tree.items():
        if strict and not isinstance(k, str):
            raise ParamError(f"key {shorten(k)} is not a name; allowed: dotted names "
                             "such as operating.speed_rpm")
        key = f"{prefix}{k}"
        sub = flatten(v, key + ".", strict) if isinstance(v, Mapping) else {key: v}
        if strict:
            for dup in sub.keys() & flat.keys():
                raise ParamError(f"{dup} is given twice (nested and dotted); give it once")
        flat.update(sub)
    return flat


def unflatten(flat: Mapping[str, Any]) -> dict[str, Any]:
    """Dotted keys -> nested mapping (the YAML form)."""
    tree: dict[str, Any] = {}
    for key, value in flat.items():
        node = tree
        *parents, leaf = key.split(".")
        for part in parents:
            node = node.setdefault(part, {})
        node[leaf] = value
    return tree


def suggest(key: str) -> str:
    """A ' Did you mean ...?' hint with the closest valid keys, or ''."""
    if not isinstance(key, str) or len(key) > 200:  # no key is that long; nothing is close
        return ""
    close = difflib.get_close_matches(key, SCHEMA.keys(), n=3, cutoff=0.5)
    if not close:
        leaf = key.rsplit(".", 1)[-1]
        close = [k for k in SCHEMA if k.rsplit(".", 1)[-1] == leaf]
    return f" Did you mean: {', '.join(close)}?" if close else ""


def load_yaml(path: str | Path) -> dict[str, Any]:
    """Read a parameter file: nested YAML, dotted keys, or ROS ``/**: ros__parameters:``.

    Returns dotted keys to raw values (validated later, by ``Params``). The file is read
    with the bounds of ``paramfiles`` (size, encoding, no aliases, depth, duplicate keys);
    a key given twice, once nested and once dotted, is an error too.
    """
    from gear_vib_node.schema.yaml_input import load_mapping

    doc = load_mapping(path)
    body = _strip_ros_wrapper(doc)
    if body is None:
        return {}
    if not isinstance(body, Mapping):
        raise ParamError(f"parameter file {path}: ros__parameters must be a mapping, "
                         f"got {type(body).__name__}")
    try:
        return flatten(body, strict=True)
    except ParamError as exc:
        raise ParamError(f"parameter file {path}: {exc}") from exc


def _strip_ros_wrapper(doc: Mapping[str, Any]) -> Mapping[str, Any]:
    """Unwrap ``<node or /**>: ros__parameters: {...}`` (ROS 2 params-file form)."""
    if len(doc) == 1:
        (inner,) = doc.values()
        if isinstance(inner, Mapping) and "ros__parameters" in inner:
            return inner["ros__parameters"]
    return doc


def parse_assignment(text: str) -> tuple[str, str]:
    """Split a CLI ``key=value`` into its parts."""
    key, sep, value = text.partition("=")
    if not sep or not key.strip():
        raise ParamError(f"--set {text!r}: expected key=value, e.g. operating.speed_rpm=1200")
    return key.strip(), value.strip()


@dataclass
class Params:
    """A resolved, validated parameter set (dotted key -> typed value)."""

    values: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def resolve(
        cls,
        preset: str | None = None,
        files: Iterable[str | Path] = (),
        overrides: Mapping[str, Any] | None = None,
    ) -> Params:
        """Schema defaults, then the preset, then files in order, then overrides."""
        from gear_vib_node.config.presets import preset_values

        # cross-key rules hold for the result, not for each layer: a file may set a fault
        # whose stiffness model comes from the command line
        params = cls({k: p.default for k, p in SCHEMA.items()})
        params = params._applied(preset_values(preset))
        for f in files:
            params = params._applied(load_yaml(f))
        return params.updated(overrides or {})

    def updated(self, changes: Mapping[str, Any]) -> Params:
        """A new validated Params with ``changes`` applied; self is left untouched."""
        new = self._applied(changes)
        new.check_consistency()
        return new

    def _applied(self, changes: Mapping[str, Any]) -> Params:
        """``changes`` coerced and range-checked key by key, without the cross-key rules."""
        values = dict(self.values)
        for key, raw in changes.items():
            if key not in SCHEMA:
                raise ParamError(f"unknown parameter {shorten(key)}.{suggest(key)}")
            spec = SCHEMA[key]
            value = spec.coerce(raw)
            spec.check(value)
            values[key] = value
        return Params(values)

    def check_consistency(self) -> None:
        """Cross-key rules the single-key ranges cannot state."""
        v = self.values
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
        _check_record_topics(v["record.topics"])
        _check_faults(v)
        _check_measurement(v)
        _check_view(v)
        if 0.0 < v["node.status_period_s"] < 0.1:
            raise ParamError(f"node.status_period_s: {v['node.status_period_s']:g} s is out of "
                             "range; allowed 0 (no status line) or [0.1, 3600] s")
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

    def __getitem__(self, key: str) -> Any:
        return self.values[key]

    @property
    def samples_per_chunk(self) -> int:
        """Output samples in one chunk: output.chunk_s at output.sample_rate_hz, >= 1."""
        return max(1, int(round(self["output.chunk_s"] * self["output.sample_rate_hz"])))

    def to_json(self) -> str:
        """The resolved parameters as JSON (sorted dotted keys), stored with every output."""
        return json.dumps(self.values, sort_keys=True)

    @classmethod
    def from_json(cls, text: str) -> Params:
        """Rebuild (and re-validate) from ``to_json`` output."""
        return cls({k: p.default for k, p in SCHEMA.items()}).updated(json.loads(text))


def _check_record_topics(topics: list[str]) -> None:
    """Every entry names a topic of msgs_doc (relative, or absolute ending in its name)."""
    from gear_vib_node.contract.topics import load_topics

    names = [n.lstrip("/") for n in load_topics()] + ["waveform"]
    for t in topics:
        if "waveform/" in t and len(t.strip("/").split("/")) >= 3:
            continue  # one waveform topic: waveform/<topic>/<channel>
        if t.strip("/").rsplit("/", 1)[-1] not in names:
            raise ParamError(f"record.topics: {shorten(t)} is not a topic; allowed: "
                             f"{', '.join(load_topics())} (or absolute names ending in one)")


TOOTH_FAULTS = {"crack": "fault.crack_depth_mm", "spall": "fault.spall_depth_um",
                "pitting": "fault.pitting_area", "breakage": "fault.tip_loss_mm",
                "wear": "fault.wear_depth_um"}  # kind -> its severity (breakage: or missing)



def _check_measurement(v: Mapping[str, Any]) -> None:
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

def _check_view(v: Mapping[str, Any]) -> None:
    """Waveforms name a channel of a stream, the sensor or the spectrum; the audio a
    sensor column in m/s^2."""
    from gear_vib_node.contract.channels import sensor_columns
    from gear_vib_node.runtime.views import waveform_choices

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


def _check_faults(v: Mapping[str, Any]) -> None:
    """Tooth faults need the tooth-resolved stiffness; their teeth must exist."""
    on = {kind: bool(v[key]) or (kind == "breakage" and v["fault.missing_tooth"])
          for kind, key in TOOTH_FAULTS.items()}
    model = v["mesh.stiffness_model"]
    for kind, key in TOOTH_FAULTS.items():
        if on[kind] and model != "potential_energy":
            shown = "fault.missing_tooth" if kind == "breakage" and not v[key] else key
            raise ParamError(
                f"{shown}: {v[shown]} needs mesh.stiffness_model potential_energy (a tooth "
                f"fault changes single teeth, which only the tooth-resolved stiffness "
                f"knows); mesh.stiffness_model is {model}")
    for kind in ("crack", "spall", "pitting", "breakage"):
        gear = v[f"fault.{kind}_gear"]
        z = v["gear.teeth_pinion" if gear == "pinion" else "gear.teeth_gear"]
        tooth = v[f"fault.{kind}_tooth"]
        if tooth >= z:
            raise ParamError(f"fault.{kind}_tooth: {tooth} is out of range for the {gear} "
                             f"({z} teeth); allowed 0 .. {z - 1}")
    gear = v["fault.pitting_gear"]
    z = v["gear.teeth_pinion" if gear == "pinion" else "gear.teeth_gear"]
    if v["fault.pitting_teeth"] > z:
        raise ParamError(f"fault.pitting_teeth: {v['fault.pitting_teeth']} is more than the "
                         f"{gear} has; allowed 1 .. {z}")


MAX_FRACTAL_WAVES = 200
MAX_SPEED_HARMONICS = 8
