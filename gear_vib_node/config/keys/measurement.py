"""The measurement chain's keys (measurement/, docs/MEASUREMENT.md): the sensors, the
housing, the DAQ and the tachometer. None of it reaches the model; none of it is live (a
sensor is not rewired while it records)."""

from __future__ import annotations

from gear_vib_node.contract.channels import SENSOR_PLACES
from gear_vib_node.schema.param import Param

# per-sensor keys: one value for every sensor, or one per entry of sensor.locations
SENSOR_LISTS = ("sensor.sensitivity_mv_per_g", "sensor.range_g",
                "sensor.mounted_resonance_hz", "sensor.highpass_hz",
                "sensor.noise_ug_per_rthz")
HOUSING_LISTS = ("housing.mode_hz", "housing.mode_damping", "housing.mode_gain")

_EACH = " One value for every sensor, or one per entry of sensor.locations."
SENSORS: tuple[Param, ...] = (
    Param("sensor.locations", "str_list", ["pinion_bearing.y", "gear_bearing.y"], "-",
          "Accelerometers, as location.direction: on a bearing of the housing "
          "(pinion_bearing, gear_bearing: driven through the housing's modes) or on a "
          "body (pinion, gear: its acceleration, as the acc_ channels); direction x, y or "
          "z. Empty: no sensor topic.", choices=SENSOR_PLACES),
    Param("sensor.decimation", "int", 2, "-",
          "The chain runs at output.sample_rate_hz and the DAQ keeps every D-th sample "
          "after its anti-alias filter: the sensor rate is output.sample_rate_hz / D "
          "(25.6 kHz at the defaults; 51.2 kHz: output.sample_rate_hz 102400).", lo=2,
          hi=64),
    Param("sensor.output", "str", "acceleration", "-",
          "What the sensor topic carries per sensor: acceleration (m/s^2, from the ADC's "
          "codes), volts (the ADC's input), or both.",
          choices=("acceleration", "volts", "both")),
    Param("sensor.sensitivity_mv_per_g", "float_list", [100.0], "mV/g",
          "Sensitivity of the accelerometer (g = 9.80665 m/s^2)." + _EACH, lo=0.0, hi=1e5,
          lo_open=True),
    Param("sensor.range_g", "float_list", [50.0], "g",
          "Measuring range: the sensor's output saturates beyond +-range (the samples are "
          "counted as clipped)." + _EACH, lo=0.0, hi=1e5, lo_open=True),
    Param("sensor.mounted_resonance_hz", "float_list", [28000.0], "Hz",
          "Mounted resonance of the accelerometer (a second-order low-pass, damping ratio "
          "0.03; stud mounts 20-35 kHz, magnets 5-12 kHz); 0 = an ideal sensor." + _EACH,
          lo=0.0, hi=1e6),
    Param("sensor.highpass_hz", "float_list", [0.5], "Hz",
          "Corner of the IEPE coupling high-pass (first order); 0 = DC coupled." + _EACH,
          lo=0.0, hi=1000.0),
    Param("sensor.noise_ug_per_rthz", "float_list", [5.0], "ug/sqrt(Hz)",
          "Noise density of the sensor, referred to acceleration, white (one-sided)."
          + _EACH, lo=0.0, hi=1e6),
    Param("sensor.seed", "int", 0, "-",
          "Seed of the sensors' noise (a counter-based draw per sensor and block of "
          "samples: the same however the run is cut; two sensors never share a stream).",
          lo=0, hi=2**31 - 1),
    Param("housing.mode_hz", "float_list", [1450.0, 3300.0, 6800.0], "Hz",
          "Frequencies of the housing's modes (a small gearbox casing: a panel mode, a "
          "shell mode and a bearing-seat mode).", lo=0.0, hi=1e6, lo_open=True),
    Param("housing.mode_damping", "float_list", [0.03, 0.02, 0.025], "-",
          "Damping ratio of each mode, in the order of housing.mode_hz.", lo=0.0, hi=1.0,
          lo_open=True, hi_open=True),
    Param("housing.mode_gain", "float_list", [2.0, 5.0, 3.0], "(m/s^2)/N",
          "Accelerance of each mode alone at its frequency (bearing force to housing "
          "acceleration), in the order of housing.mode_hz.", lo=0.0, hi=1e4, lo_open=True),
    Param("housing.coupling", "float", 0.3, "-",
          "Share of the other bearing's force that reaches a sensor on a bearing through "
          "the casing.", lo=0.0, hi=1.0),
    Param("daq.bits", "int", 24, "-", "Resolution of the DAQ's ADC.", lo=8, hi=32),
    Param("daq.full_scale_range_v", "float", 10.0, "V",
          "Input range of the ADC, from -range/2 to +range/2 (one code: range / 2^bits); "
          "beyond it the codes clip (counted).", lo=0.0, hi=1000.0, lo_open=True),
)

TACHO: tuple[Param, ...] = (  # the tachometers
    Param("tacho.pulses_per_rev", "int", 1, "-",
          "Tachometer pulses per revolution: 1 is a keyphasor, more an encoder.", lo=1,
          hi=10000),
    Param("tacho.shafts", "str", "pinion", "-",
          "Which shafts carry a tachometer.", choices=("pinion", "gear", "both")),
    Param("tacho.duty", "float", 0.5, "-",
          "Share of each pulse period the signal is high.", lo=0.0, hi=1.0, lo_open=True,
          hi_open=True),
    Param("tacho.high_v", "float", 5.0, "V", "The high level (TTL: 5 V); low is 0 V.",
          lo=0.1, hi=50.0),
    Param("tacho.angle_deg", "float", 0.0, "deg",
          "Where on each shaft the first pulse rises, from its tooth 0.", lo=-360.0,
          hi=360.0),
)
