"""Condition indicators computed from output channels (numerics only, no I/O).

What a diagnostics engineer does to a gearbox signal, on the simulator's output:

- ``revolutions``: the signal resampled on the rotation angle of a shaft (its unwrapped
  angle channel, e.g. ``angle_pinion``), one row per complete revolution: order tracking;
- ``synchronous_average``: their mean, the time-synchronous average (TSA), which keeps
  what is locked to that shaft and averages the rest away;
- ``order_spectrum``: the amplitude spectrum of whole revolutions against the shaft
  order (cycles per revolution), where the mesh and its sidebands fall on exact bins;
- ``sidebands``: the amplitudes at the mesh order's sidebands z +- k, the classic sign of a
  local tooth fault (a modulation once per revolution of the faulty gear);
- ``residual``: the TSA without its mesh harmonics (and their nearest sidebands), where
  a local fault shows as one event per revolution;
- ``order_map``: order spectra of consecutive windows of revolutions against the speed,
  the order map of a run-up (the mesh a straight line at z1, however the speed moves).

The angle may be a shaft's angle channel or one rebuilt from tachometer pulses
(``tacho.angle_from_pulses``).

And the standard gear condition indicators (Stewart 1977; Zakrajsek 1993; Lebold,
McClintic, Campbell, Byington, Maynard 2000, "Review of vibration analysis methods for
gearbox diagnostics and prognostics"; Hanna et al. 2011 for the sideband energy ratio):

- statistics of any signal: ``rms``, ``peak``, ``peak_to_peak``, ``crest_factor``,
  ``kurtosis`` (normalised, not excess: Gaussian 3), ``skewness``;
- the signals of one revolution that Lebold names, from a TSA: ``regular_signal`` (shaft
  orders and mesh harmonics), ``difference_signal`` (the TSA less those and the mesh
  harmonics' first-order sidebands) and ``residual_signal`` (the TSA less the shaft orders
  and mesh harmonics only, the sidebands kept). The older ``residual`` is neither: it
  removes the mesh harmonics and their sidebands but keeps the shaft orders;
- the indicators: ``fm0``, ``fm4``, ``m6a``, ``m8a``, ``na4``, ``residual_kurtosis`` (the
  kurtosis of the whole TSA's residual signal: NA4 without its running baseline),
  ``energy_ratio``, ``sideband_energy_ratio``; ``condition_indicators`` computes them all
  for one channel and its shaft's angle, named and in the order of ``INDICATORS`` (unit,
  meaning).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def revolutions(x: np.ndarray, angle: np.ndarray, per_rev: int | None = None) -> np.ndarray:
    """``x`` resampled (linearly) on ``per_rev`` equal angle steps per revolution of the
    shaft whose unwrapped angle (rad) is ``angle``: (complete revolutions, per_rev).

    Revolutions count from the first sample's angle rounded up to a whole turn, so row r
    column j is x at the angle 2 pi (r0 + r + j / per_rev); the angle must increase.
    ``per_rev`` defaults to the samples per revolution (rounded): at a constant speed with
    a whole number of samples per revolution the grid is the samples themselves, and no
    interpolation error leaks into orders that are not there (linear interpolation of
    content near the Nyquist frequency would)."""
    x, angle = np.asarray(x, float), np.asarray(angle, float)
    if x.shape != angle.shape or x.ndim != 1:
        raise ValueError(f"x and angle must be 1-D of one length; got {x.shape}, "
                         f"{angle.shape}")
    if np.any(np.diff(angle) <= 0.0):
        raise ValueError("angle must increase monotonically (an unwrapped angle channel)")
    turns = angle / (2.0 * np.pi)
    r0 = int(np.ceil(turns[0] - 1e-9))
    n = int(np.floor(turns[-1] + 1e-9)) - r0
    if n < 1:
        raise ValueError(f"the signal spans {turns[-1] - turns[0]:.3g} revolutions; "
                         "at least one complete revolution is needed")
    if per_rev is None:
        per_rev = max(16, int(round((x.size - 1) / (turns[-1] - turns[0]))))
    grid = r0 + np.arange(n * per_rev) / per_rev
    return np.interp(grid, turns, x).reshape(n, per_rev)


def synchronous_average(x: np.ndarray, angle: np.ndarray, per_rev: int | None = None
                        ) -> np.ndarray:
    """The time-synchronous average of ``x`` over the complete revolutions (per_rev
    points, from angle 0 of the shaft's revolution; see ``revolutions``)."""
    return revolutions(x, angle, per_rev).mean(axis=0)


def order_spectrum(x: np.ndarray, angle: np.ndarray, per_rev: int | None = None
                   ) -> tuple[np.ndarray, np.ndarray]:
    """(orders, amplitude) of ``x`` over its complete revolutions: the single-sided
    amplitude (x's unit) against the shaft order, resolved to 1 / revolutions. Whole
    revolutions need no window: an order locked to the shaft falls on one bin."""
    rows = revolutions(x, angle, per_rev)
    flat = rows.ravel() - rows.mean()
    spectrum = np.abs(np.fft.rfft(flat)) * 2.0 / flat.size
    orders = np.arange(spectrum.size) / rows.shape[0]
    return orders, spectrum


def sidebands(orders: np.ndarray, amplitude: np.ndarray, mesh_order: int,
              ks: tuple[int, ...] = (1, 2, 3), harmonic: int = 1) -> dict[int, float]:
    """Amplitudes at the orders harmonic * mesh_order +- k (k in ``ks``): {+k: .., -k: ..}."""
    step = orders[1] - orders[0]
    centre = harmonic * mesh_order
    out = {}
    for k in ks:
        for sign in (1, -1):
            i = int(round((centre + sign * k) / step))
            out[sign * k] = float(amplitude[i])
    return out


def sideband_level(x: np.ndarray, angle: np.ndarray, mesh_order: int,
                   ks: tuple[int, ...] = (1, 2, 3), per_rev: int | None = None) -> float:
    """The RMS sum of the first mesh harmonic's sidebands z +- k (x's unit): one number
    that grows with a local tooth fault."""
    orders, amp = order_spectrum(x, angle, per_rev)
    levels = np.array(list(sidebands(orders, amp, mesh_order, ks).values()))
    return float(np.sqrt(np.sum(levels**2) / 2.0))


def residual(tsa: np.ndarray, mesh_order: int, width: int = 1) -> np.ndarray:
    """The TSA without its mean, its mesh harmonics (orders m z) and the ``width`` orders
    on each side of them: what is left of one revolution after the regular meshing,
    where a local fault shows as one event (after Stewart; with width 1, his difference
    signal). Unlike Lebold's ``difference_signal`` it keeps the shaft orders, and unlike
    his ``residual_signal`` it removes the sidebands."""
    spec = np.fft.rfft(tsa)
    spec[0] = 0.0
    for h in range(mesh_order, spec.size, mesh_order):
        spec[max(h - width, 0):h + width + 1] = 0.0
    return np.fft.irfft(spec, n=tsa.size)


def order_map(x: np.ndarray, angle: np.ndarray, speed: np.ndarray, revs: int = 8,
              per_rev: int | None = None, max_order: float = 80.0
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(rpm, orders, amplitude): order spectra of consecutive windows of ``revs`` whole
    revolutions (a run-up's order map), each at its mean speed (``speed`` in rad/s, as
    the speed channels give it): amplitude is (windows, orders up to ``max_order``)."""
    rows = revolutions(x, angle, per_rev)
    n_win = rows.shape[0] // revs
    if n_win < 1:
        raise ValueError(f"{rows.shape[0]} whole revolutions; an order map needs at least "
                         f"{revs}")
    per = rows.shape[1]
    orders = np.arange(revs * per // 2 + 1) / revs
    keep = orders <= max_order
    amp = np.empty((n_win, int(np.count_nonzero(keep))))
    turns = np.asarray(angle, float) / (2.0 * np.pi)
    r0 = int(np.ceil(turns[0] - 1e-9))
    rpm = np.empty(n_win)
    for w in range(n_win):
        seg = rows[w * revs:(w + 1) * revs].ravel()
        seg = seg - seg.mean()
        amp[w] = (np.abs(np.fft.rfft(seg)) * 2.0 / seg.size)[keep]
        inside = (turns >= r0 + w * revs) & (turns < r0 + (w + 1) * revs)
        rpm[w] = float(np.mean(np.asarray(speed)[inside])) * 60.0 / (2.0 * np.pi)
    return rpm, orders[keep], amp


# --- Gear condition indicators ------------------------------------------------------------

SHAFT_ORDERS = (1, 2)  # once per revolution (unbalance, run-out) and twice (misalignment)
SER_SIDEBANDS = 6  # Hanna et al.: the first 6 sidebands on each side of the mesh


def _values(x: np.ndarray) -> np.ndarray:
    x = np.asarray(x, float)
    if x.ndim != 1 or x.size < 2:
        raise ValueError(f"need a 1-D signal of at least 2 samples; got shape {x.shape}")
    return x


def _standardised_moment(x: np.ndarray, k: int) -> float:
    """mean((x - mean)^k) / mean((x - mean)^2)^(k/2), nan for a constant signal.

    Written with means rather than Lebold's N^(k/2 - 1) sum / sum^(k/2): the same number,
    without the sums of 8th powers that overflow for large signals."""
    dev = _values(x) - np.mean(x)
    m2 = float(np.mean(dev**2))
    if m2 == 0.0:  # no spread to normalise by: a constant says nothing about its shape
        return float("nan")
    return float(np.mean(dev**k) / m2 ** (k / 2))


def rms(x: np.ndarray) -> float:
    """Root mean square sqrt(mean(x^2)) (x's unit); the mean is not removed, as in Lebold
    et al. 2000 (an offset is energy the sensor sees)."""
    return float(np.sqrt(np.mean(_values(x) ** 2)))


def peak(x: np.ndarray) -> float:
    """Peak value max |x| (x's unit)."""
    return float(np.max(np.abs(_values(x))))


def peak_to_peak(x: np.ndarray) -> float:
    """Peak-to-peak value max x - min x (x's unit)."""
    x = _values(x)
    return float(np.max(x) - np.min(x))


def crest_factor(x: np.ndarray) -> float:
    """Crest factor peak / RMS (1): sqrt(2) for a sine; grows with impulses that add
    little energy (Lebold et al. 2000); nan for an all-zero signal."""
    level = rms(x)
    return peak(x) / level if level > 0.0 else float("nan")


def kurtosis(x: np.ndarray) -> float:
    """Kurtosis, the normalised 4th central moment N sum (x - x_mean)^4 /
    (sum (x - x_mean)^2)^2 (1). Not the excess kurtosis: Gaussian noise gives 3, a sine
    1.5; peaky signals (impacts) more than 3 (Lebold et al. 2000)."""
    return _standardised_moment(x, 4)


def skewness(x: np.ndarray) -> float:
    """Skewness, the normalised 3rd central moment sqrt(N) sum (x - x_mean)^3 /
    (sum (x - x_mean)^2)^(3/2) (1): 0 for a symmetric distribution, 2 for an exponential
    one (Lebold et al. 2000)."""
    return _standardised_moment(x, 3)


def _orders(tsa: np.ndarray, mesh_order: int, shaft_orders: Sequence[int] = (),
            sidebands_of_mesh: int = 0) -> np.ndarray:
    """Indices of the TSA's rfft bins (= shaft orders, one revolution long) at the given
    shaft orders, the mesh harmonics m z up to the Nyquist order and their sidebands
    m z +- 1..sidebands_of_mesh."""
    n_bins = tsa.size // 2 + 1
    if int(mesh_order) != mesh_order or mesh_order < 2:
        raise ValueError(f"mesh_order must be the tooth count (an integer >= 2); got "
                         f"{mesh_order}")
    if mesh_order >= n_bins:
        raise ValueError(f"a TSA of {tsa.size} points resolves orders up to {n_bins - 1}; "
                         f"the mesh order {mesh_order} needs more points per revolution")
    if any(int(k) != k or k < 1 for k in shaft_orders):
        raise ValueError(f"shaft_orders must be positive integers; got {shaft_orders}")
    picked = {int(k) for k in shaft_orders}
    for h in range(mesh_order, n_bins, mesh_order):
        picked.add(h)
        for k in range(1, sidebands_of_mesh + 1):
            picked.update((h - k, h + k))
    return np.array(sorted(i for i in picked if 0 < i < n_bins), dtype=int)


def _keep(tsa: np.ndarray, bins: np.ndarray) -> np.ndarray:
    """The TSA with only the rfft bins ``bins``."""
    spec = np.fft.rfft(tsa)
    out = np.zeros_like(spec)
    out[bins] = spec[bins]
    return np.fft.irfft(out, n=tsa.size)


def _drop(tsa: np.ndarray, bins: np.ndarray) -> np.ndarray:
    """The TSA without its mean (order 0) and the rfft bins ``bins``. The mean goes too: an
    offset is no meshing and would only inflate the RMS of what is left."""
    spec = np.fft.rfft(tsa)
    spec[0] = 0.0
    spec[bins] = 0.0
    return np.fft.irfft(spec, n=tsa.size)


def _tsa(tsa: np.ndarray) -> np.ndarray:
    tsa = _values(tsa)
    if tsa.size < 4:
        raise ValueError(f"a TSA needs some points per revolution; got {tsa.size}")
    return tsa


def regular_signal(tsa: np.ndarray, mesh_order: int,
                   shaft_orders: Sequence[int] = SHAFT_ORDERS) -> np.ndarray:
    """Lebold's regular signal (TSA's unit): the part of the TSA (one revolution of the
    shaft whose gear has ``mesh_order`` teeth) at the mesh harmonics m z (all up to the
    TSA's Nyquist order) and at the ``shaft_orders``: the meshing of healthy teeth and the
    shaft's own once- (and twice-) per-revolution motion. Its sidebands are not in it."""
    tsa = _tsa(tsa)
    return _keep(tsa, _orders(tsa, mesh_order, shaft_orders))


def difference_signal(tsa: np.ndarray, mesh_order: int,
                      shaft_orders: Sequence[int] = SHAFT_ORDERS) -> np.ndarray:
    """Lebold's difference signal d (TSA's unit): the TSA less its mean, the regular
    meshing components (``shaft_orders`` and mesh harmonics m z) and the mesh harmonics'
    first-order sidebands m z +- 1 (after Stewart 1977). What is left is what a healthy
    gear does not make: a local tooth fault shows as a peak once per revolution, hence
    FM4, M6A, M8A and the energy ratio on it. See ``residual_signal`` (sidebands kept)."""
    tsa = _tsa(tsa)
    return _drop(tsa, _orders(tsa, mesh_order, shaft_orders, sidebands_of_mesh=1))


def residual_signal(tsa: np.ndarray, mesh_order: int,
                    shaft_orders: Sequence[int] = SHAFT_ORDERS) -> np.ndarray:
    """Lebold's residual signal r (TSA's unit): the TSA less its mean, the ``shaft_orders``
    and the mesh harmonics m z, the first-order sidebands kept (unlike
    ``difference_signal``), since the modulation a growing fault puts there is what NA4
    follows (Zakrajsek 1993). Not the older ``residual``, which drops the sidebands and
    keeps the shaft orders."""
    tsa = _tsa(tsa)
    return _drop(tsa, _orders(tsa, mesh_order, shaft_orders))


def fm0(tsa: np.ndarray, mesh_order: int) -> float:
    """FM0 (Stewart 1977) (1): the TSA's peak-to-peak over the sum of the amplitudes of
    its mesh harmonics m z (up to the TSA's Nyquist order). Major faults (a broken tooth,
    heavy wear) raise the peak-to-peak more than the meshing: 2 for a pure mesh tone."""
    tsa = _tsa(tsa)
    mesh = _orders(tsa, mesh_order)
    amp = np.abs(np.fft.rfft(tsa)[mesh]) * 2.0 / tsa.size
    if tsa.size % 2 == 0:  # the Nyquist bin is real: its amplitude is |X| / N, not 2 |X| / N
        amp[mesh == tsa.size // 2] /= 2.0
    total = float(np.sum(amp))
    return peak_to_peak(tsa) / total if total > 0.0 else float("nan")


def fm4(d: np.ndarray) -> float:
    """FM4 (Stewart 1977) (1): the kurtosis of the difference signal ``d``
    (``difference_signal``): 3 for a healthy gear (Gaussian-like d), more when one tooth
    makes a peak."""
    return kurtosis(d)


def m6a(d: np.ndarray) -> float:
    """M6A (Martin 1989, in Lebold et al. 2000) (1): N^2 sum (d - d_mean)^6 /
    (sum (d - d_mean)^2)^3 of the difference signal ``d``; 15 for Gaussian d, more
    sensitive to peaks than FM4."""
    return _standardised_moment(d, 6)


def m8a(d: np.ndarray) -> float:
    """M8A (Martin 1989, in Lebold et al. 2000) (1): N^3 sum (d - d_mean)^8 /
    (sum (d - d_mean)^2)^4 of the difference signal ``d``; 105 for Gaussian d."""
    return _standardised_moment(d, 8)


def na4(residuals: Sequence[np.ndarray]) -> np.ndarray:
    """NA4 (Zakrajsek 1993; Lebold et al. 2000) (1) of each of M records, the residual
    signals r_j (``residual_signal``) of successive TSAs, N points each: for record m,

        NA4_m = N sum_i (r_mi - r_m_mean)^4 / ((1/m) sum_{j=1..m} sum_i (r_ji - r_j_mean)^2)^2,

    the kurtosis of the current record normalised not by its own variance but by the mean
    variance of the records so far: a fault that grows raises the current 4th moment
    against a healthy reference instead of being normalised away as it spreads. Returns
    the M values (the first is the kurtosis of the first record)."""
    rows = [_values(r) for r in residuals]
    if not rows:
        raise ValueError("na4 needs at least one residual record")
    if len({r.size for r in rows}) != 1:
        raise ValueError(f"the records must have one length; got {[r.size for r in rows]}")
    dev = np.array(rows) - np.mean(rows, axis=1, keepdims=True)
    n = dev.shape[1]
    fourth = n * np.sum(dev**4, axis=1)
    running = np.cumsum(np.sum(dev**2, axis=1)) / np.arange(1, len(rows) + 1)
    with np.errstate(divide="ignore", invalid="ignore"):  # all-zero records give nan
        return np.where(running > 0.0, fourth / running**2, np.nan)


def energy_ratio(tsa: np.ndarray, mesh_order: int,
                 shaft_orders: Sequence[int] = SHAFT_ORDERS) -> float:
    """Energy ratio (Swansson 1980, in Lebold et al. 2000) (1): RMS of the difference
    signal over RMS of the regular signal, the share of energy that the healthy meshing
    does not explain; rises with heavy, distributed damage, where FM4 stays near 3."""
    regular = rms(regular_signal(tsa, mesh_order, shaft_orders))
    diff = rms(difference_signal(tsa, mesh_order, shaft_orders))
    return diff / regular if regular > 0.0 else float("nan")


def sideband_energy_ratio(x: np.ndarray, angle: np.ndarray, mesh_order: int,
                          count: int = SER_SIDEBANDS, per_rev: int | None = None) -> float:
    """Sideband energy ratio (Hanna et al. 2011, GE Bently Nevada) (1): the sum of the
    amplitudes of the first ``count`` sidebands on each side of the first mesh harmonic,
    z +- 1..count orders of the shaft whose unwrapped angle (rad) is ``angle``, over the
    mesh harmonic's amplitude, from ``order_spectrum`` (exact bins over whole
    revolutions). About 0 for a healthy gear, it grows as a tooth fault modulates the
    mesh once per revolution."""
    if not 1 <= count < mesh_order:
        raise ValueError(f"count must be from 1 to mesh_order - 1 = {mesh_order - 1}; "
                         f"got {count}")
    orders, amp = order_spectrum(x, angle, per_rev)
    if mesh_order + count > orders[-1]:
        raise ValueError(f"the order spectrum ends at order {orders[-1]:g}; the sidebands "
                         f"up to {mesh_order + count} need more points per revolution")
    bands = sidebands(orders, amp, mesh_order, tuple(range(1, count + 1)))
    mesh = float(amp[int(round(mesh_order / (orders[1] - orders[0])))])
    return float(sum(bands.values())) / mesh if mesh > 0.0 else float("nan")


def order_amplitude(tsa: np.ndarray, order: int) -> float:
    """The amplitude (the signal's unit, zero to peak) of shaft ``order`` in the
    synchronous average over one revolution: what a vibration analyst reads at 1x
    (unbalance, run-out) and 2x (misalignment)."""
    if int(order) != order or not 1 <= order < tsa.size // 2:
        raise ValueError(f"order {order}: allowed 1 .. {tsa.size // 2 - 1} for a TSA of "
                         f"{tsa.size} points")
    return float(2.0 * np.abs(np.fft.rfft(tsa)[int(order)]) / tsa.size)


X_UNIT = "x"  # in INDICATORS: the unit of the signal itself (e.g. m/s^2 for acc_y1)

INDICATORS: dict[str, tuple[str, str]] = {
    "rms": (X_UNIT, "root mean square of the raw signal"),
    "peak": (X_UNIT, "largest |x| of the raw signal"),
    "crest_factor": ("1", "peak / RMS of the raw signal"),
    "kurtosis": ("1", "normalised 4th central moment of the raw signal (Gaussian 3)"),
    "skewness": ("1", "normalised 3rd central moment of the raw signal"),
    "fm0": ("1", "TSA peak-to-peak / sum of the mesh-harmonic amplitudes (Stewart)"),
    "fm4": ("1", "kurtosis of the TSA's difference signal (Stewart)"),
    "m6a": ("1", "normalised 6th moment of the difference signal (Martin; Gaussian 15)"),
    "m8a": ("1", "normalised 8th moment of the difference signal (Martin; Gaussian 105)"),
    "na4": ("1", "kurtosis of the last record's residual over the records' mean variance "
                 "(Zakrajsek)"),
    "residual_kurtosis": ("1", "kurtosis of the TSA's residual signal (Gaussian 3)"),
    "energy_ratio": ("1", "RMS of the difference signal / RMS of the regular signal"),
    "sideband_energy_ratio": ("1", "sum of the sidebands z +- 1..6 / the mesh amplitude "
                                   "(Hanna et al.)"),
    "order_1x": (X_UNIT, "amplitude of the shaft's 1st order in the TSA (unbalance, "
                         "run-out)"),
    "order_2x": (X_UNIT, "amplitude of the shaft's 2nd order in the TSA (misalignment)"),
    "revolutions": ("1", "complete shaft revolutions used"),
}


def condition_indicators(x: np.ndarray, angle: np.ndarray, mesh_order: int, records: int = 4,
                         per_rev: int | None = None) -> dict[str, float]:
    """Every indicator of ``INDICATORS``, in its order, for the signal ``x`` and the
    unwrapped angle (rad) of the shaft that carries the gear of ``mesh_order`` teeth.

    rms, peak, crest_factor, kurtosis and skewness are of the raw ``x``; fm0, fm4, m6a, m8a,
    energy_ratio and residual_kurtosis of the TSA over all complete revolutions (``per_rev``
    points, see ``revolutions``); sideband_energy_ratio from the order spectrum; na4 that
    of the last of ``records`` consecutive equal groups of revolutions (the latest ones, so
    that the last record ends with the signal), each group its own TSA and ``residual_signal``;
    revolutions the count of complete revolutions. Raises ValueError for less than
    ``records`` complete revolutions (at least one)."""
    x = _values(x)
    if int(records) != records or records < 1:
        raise ValueError(f"records must be a positive integer; got {records}")
    rows = revolutions(x, angle, per_rev)  # raises for less than one revolution
    n, per = rows.shape
    if n < records:
        raise ValueError(f"{n} complete revolutions; NA4 over {records} records needs at "
                         f"least {records} (a longer signal, or fewer records)")
    tsa = rows.mean(axis=0)
    d = difference_signal(tsa, mesh_order)
    group = n // records
    latest = rows[n - records * group:].reshape(records, group, per).mean(axis=1)
    out = {
        "rms": rms(x), "peak": peak(x), "crest_factor": crest_factor(x),
        "kurtosis": kurtosis(x), "skewness": skewness(x),
        "fm0": fm0(tsa, mesh_order), "fm4": fm4(d), "m6a": m6a(d), "m8a": m8a(d),
        "na4": float(na4([residual_signal(t, mesh_order) for t in latest])[-1]),
        "residual_kurtosis": kurtosis(residual_signal(tsa, mesh_order)),
        "energy_ratio": energy_ratio(tsa, mesh_order),
        "sideband_energy_ratio": sideband_energy_ratio(x, angle, mesh_order,
                                                       per_rev=per_rev),
        "order_1x": order_amplitude(tsa, 1), "order_2x": order_amplitude(tsa, 2),
        "revolutions": float(n),
    }
    return {name: out[name] for name in INDICATORS}
