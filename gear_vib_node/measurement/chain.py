"""The measurement chain, from the model's chunk to what a DAQ records: per sensor the
source (a bearing's force through the housing, or a body's acceleration), the
accelerometer, then the DAQ; all at the model's output rate (the chain's internal rate),
decimated to the sensor rate.

``SensorChain.process`` takes chunks in order and returns the sensor samples whose
anti-alias window is complete: the same samples, bit for bit, however the run is cut.
A sample's window reaches ``lookahead_samples`` internal samples past it, so a stream
runs that far behind the model; a run that ends (runtime/offline.py) is simulated that
much further, and those rows complete exactly the sensor samples up to its last output
sample.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gear_vib_node.config.keys.measurement import SENSOR_LISTS
from gear_vib_node.config.params import Params
from gear_vib_node.contract.channels import sensor_columns
from gear_vib_node.jit import kernel
from gear_vib_node.measurement.acquisition import PASSBAND, Adc, Daq
from gear_vib_node.measurement.filters import Sos, pad_sections
from gear_vib_node.measurement.housing import AXES, Housing, drive_at
from gear_vib_node.measurement.sensor import Accelerometer, G, sensor_sections
from gear_vib_node.model.outputs import OUTPUTS
from gear_vib_node.model.slots import HOUSING, N_STATE

BEARINGS = {"pinion_bearing": 0, "gear_bearing": 1}
BODY_CHANNELS = {"pinion": ("acc_x1", "acc_y1", "acc_z1"), "gear": ("acc_x2", "acc_y2",
                                                                    "acc_z2")}


@dataclass
class SensorSamples:
    """One chunk's sensor samples: ``index`` of the first (sample j at t = j / rate),
    the table (t, then the columns in ``names`` order) and the samples clipped in it,
    per sensor, at the sensor (internal rate) and at the ADC."""

    index: int
    table: np.ndarray
    sensor_clipped: np.ndarray
    adc_clipped: np.ndarray


class SensorChain:
    """Every configured sensor, from the model's chunks to the sensor topic's rows."""

    def __init__(self, params: Params):
        self.fs_internal = float(params["output.sample_rate_hz"])
        self.step = int(params["sensor.decimation"])
        self.rate_hz = self.fs_internal / self.step  # as runmeta.sensor_rate_hz says
        edge = PASSBAND * self.rate_hz
        self.housing = Housing.of(params, self.fs_internal, edge)
        places = params["sensor.locations"]
        per = {key: _per_sensor(params[key], len(places)) for key in SENSOR_LISTS}
        self.sensors = [Accelerometer(
            place, per["sensor.sensitivity_mv_per_g"][i] * 1e-3 / G,
            per["sensor.range_g"][i] * G, per["sensor.mounted_resonance_hz"][i],
            per["sensor.highpass_hz"][i], per["sensor.noise_ug_per_rthz"][i],
            int(params["sensor.seed"]), self.fs_internal, self.rate_hz, edge)
            for i, place in enumerate(places)]
        self._modes = [Sos(pad_sections(self.housing.sections(), 4), parallel=True)
                       if place.split(".")[0] in BEARINGS else None for place in places]
        adc = Adc(int(params["daq.bits"]), float(params["daq.full_scale_range_v"]))
        self._daq = [Daq(self.step) for _ in places]
        self.adc = adc
        self.output = params["sensor.output"]
        self.names = self._names()
        # the ball supports' force on the housing is not a spring's: the model's rows
        # carry it
        self.ball = params["supports.bearing_model"] == "ball"
        self.clipped_sensor = np.zeros(len(places), dtype=np.int64)
        self.clipped_adc = np.zeros(len(places), dtype=np.int64)

    @classmethod
    def of(cls, params: Params) -> SensorChain | None:
        """The chain of a parameter set; None without sensors."""
        return cls(params) if params["sensor.locations"] else None

    @classmethod
    def warm_up(cls, params: Params) -> None:
        """Run a throw-away chain on rows at rest, so that its compiled kernels are loaded
        (or compiled) before a stream starts, not in its first chunk."""
        chain = cls.of(params)
        if chain is None:
            return
        n = 2 * chain._daq[0].taps.size + 2 * chain.step
        width = HOUSING + 4 if chain.ball else N_STATE
        chain.process(0, np.zeros((n, width)), np.zeros((n, len(OUTPUTS))))

    def _names(self) -> list[str]:
        return ["t", *sensor_columns([s.place for s in self.sensors], self.output)]

    @property
    def delay_s(self) -> float:
        """How far the sensor stream runs behind the model (s)."""
        return self.lookahead_samples / self.fs_internal

    @property
    def lookahead_samples(self) -> int:
        """Internal samples the anti-alias window reaches past a sensor sample: the model
        rows after a run's last output sample that its last sensor samples need (58, 1.1
        ms, at the defaults)."""
        return self._daq[0].delay_samples if self._daq else 0

    def sensed(self, i: int, states: np.ndarray, values: np.ndarray
               ) -> tuple[np.ndarray, int]:
        """(volts, clipped samples) of sensor i at the internal rate for one chunk's rows:
        on a bearing, the housing's modes driven by the support forces and the sensor, in
        one compiled pass; on a body, its acceleration channel through the sensor."""
        sensor = self.sensors[i]
        location, axis = sensor.place.split(".")
        if location not in BEARINGS:
            column = OUTPUTS.index(BODY_CHANNELS[location][AXES.index(axis)])
            return sensor.sense(np.ascontiguousarray(values[:, column]))
        out = np.empty(states.shape[0])
        if out.size == 0:
            return out, 0
        states = np.ascontiguousarray(states)
        modes = self._modes[i]
        body, a = BEARINGS[location], AXES.index(axis)
        if self.ball and a < 2:  # the ball supports' radial force, beside the state
            own, other = HOUSING + 2 * body + a, HOUSING + 2 * (1 - body) + a
            c = self.housing.coupling
            # at rest the housing does not move: its modes have no static response
            clipped = _ball_sensor(states, own, other, c, modes.sos,
                                   modes.state(states[0, own] + c * states[0, other]),
                                   *sensor.sense_args(0.0), np.empty(out.size), out)
            return out, int(clipped)
        drive = self.housing.drive_args(body, a)
        zi = modes.state(drive_at(states[0], *drive))
        clipped = _bearing_sensor(states, *drive, modes.sos, zi, *sensor.sense_args(0.0),
                                  np.empty(out.size), out)
        return out, int(clipped)

    def process(self, first_index: int, states: np.ndarray, values: np.ndarray
                ) -> SensorSamples:
        """The sensor samples now complete, given the chunk whose first row is output
        sample ``first_index`` (the chunks in order)."""
        columns = []
        first = 0
        clip_s = np.zeros(len(self.sensors), dtype=np.int64)
        clip_a = np.zeros(len(self.sensors), dtype=np.int64)
        for i, sensor in enumerate(self.sensors):
            volts, clip_s[i] = self.sensed(i, states, values)
            first, v = self._daq[i].decimate(first_index, volts)
            v += sensor.noise_volts(first, v.size)
            q, clip_a[i] = self.adc.convert(v)
            if self.output in ("acceleration", "both"):
                columns.append(q / sensor.sensitivity_v)
            if self.output in ("volts", "both"):
                columns.append(q)
        n = columns[0].size
        t = (first + np.arange(n)) * self.step / self.fs_internal  # k / fs, as the model
        self.clipped_sensor += clip_s
        self.clipped_adc += clip_a
        return SensorSamples(first, np.column_stack([t, *columns]).reshape(n, len(self.names)),
                             clip_s, clip_a)


def _per_sensor(values: list[float], n: int) -> list[float]:
    """A per-sensor list: one value for all, or one each."""
    return list(values) * n if len(values) == 1 else list(values)


@kernel
def _bearing_sensor(states: np.ndarray, own: int, other: int, k: float, c_own: float,
                    c_other: float, coupling: float, mode_sos: np.ndarray,
                    mode_zi: np.ndarray, sensor_sos: np.ndarray, sensor_zi: np.ndarray,
                    range_ms2: float, volts_per_ms2: float, drive: np.ndarray,
                    out: np.ndarray) -> int:
    """Per state row: the linear supports' force (into ``drive``), then the housing and
    the sensor (``_housing_sensor``)."""
    n = states.shape[0]
    for r in range(n):
        drive[r] = drive_at(states[r], own, other, k, c_own, c_other, coupling)
    return _housing_sensor(drive, mode_sos, mode_zi, sensor_sos, sensor_zi, range_ms2,
                           volts_per_ms2, out)


@kernel
def _ball_sensor(states: np.ndarray, own: int, other: int, coupling: float,
                 mode_sos: np.ndarray, mode_zi: np.ndarray, sensor_sos: np.ndarray,
                 sensor_zi: np.ndarray, range_ms2: float, volts_per_ms2: float,
                 drive: np.ndarray, out: np.ndarray) -> int:
    """Per row: the ball bearings' force on the housing, the columns ``own`` and
    ``other`` of the rows (numerics/simulation.py puts them after the state), into
    ``drive``; then the housing and the sensor (``_housing_sensor``)."""
    n = states.shape[0]
    for r in range(n):
        drive[r] = states[r, own] + coupling * states[r, other]
    return _housing_sensor(drive, mode_sos, mode_zi, sensor_sos, sensor_zi, range_ms2,
                           volts_per_ms2, out)


@kernel(inline=True)
def _housing_sensor(drive: np.ndarray, mode_sos: np.ndarray, mode_zi: np.ndarray,
                    sensor_sos: np.ndarray, sensor_zi: np.ndarray, range_ms2: float,
                    volts_per_ms2: float, out: np.ndarray) -> int:
    """The housing's modes driven by ``drive`` (summed into out), the sensor (in place);
    the volts in out, the count of clipped samples returned. Passes short enough to keep
    their state in registers (one fused loop ran slower); the modes four at a time
    (``mode_sos`` padded with silent sections to a multiple of four), so that their
    recursions overlap. Each sample sees the same operations in the same order however
    the run is cut."""
    n = drive.size
    for g in range(0, mode_sos.shape[0], 4):
        s0, s1, s2, s3 = (mode_sos[g], mode_sos[g + 1], mode_sos[g + 2], mode_sos[g + 3])
        p0, q0 = mode_zi[g, 0], mode_zi[g, 1]
        p1, q1 = mode_zi[g + 1, 0], mode_zi[g + 1, 1]
        p2, q2 = mode_zi[g + 2, 0], mode_zi[g + 2, 1]
        p3, q3 = mode_zi[g + 3, 0], mode_zi[g + 3, 1]
        for r in range(n):
            v = drive[r]
            y0 = s0[0] * v + p0
            y1 = s1[0] * v + p1
            y2 = s2[0] * v + p2
            y3 = s3[0] * v + p3
            p0, q0 = s0[1] * v - s0[4] * y0 + q0, s0[2] * v - s0[5] * y0
            p1, q1 = s1[1] * v - s1[4] * y1 + q1, s1[2] * v - s1[5] * y1
            p2, q2 = s2[1] * v - s2[4] * y2 + q2, s2[2] * v - s2[5] * y2
            p3, q3 = s3[1] * v - s3[4] * y3 + q3, s3[2] * v - s3[5] * y3
            total = ((y0 + y1) + y2) + y3
            out[r] = total if g == 0 else out[r] + total
        mode_zi[g, 0], mode_zi[g, 1] = p0, q0
        mode_zi[g + 1, 0], mode_zi[g + 1, 1] = p1, q1
        mode_zi[g + 2, 0], mode_zi[g + 2, 1] = p2, q2
        mode_zi[g + 3, 0], mode_zi[g + 3, 1] = p3, q3
    return sensor_sections(sensor_sos, sensor_zi, range_ms2, volts_per_ms2, out)
