"""Smoke tests of the figures: plot_file on an npz, an MCAP recording and a sweep CSV."""

from __future__ import annotations

import csv
import sys
from pathlib import Path

import numpy as np
import pytest

matplotlib = pytest.importorskip("matplotlib")
matplotlib.use("Agg")

from matplotlib.figure import Figure  # noqa: E402

from gear_vib_node.plots.diagnostics import plot_order_comparison, plot_revolution_comparison  # noqa: E402
from gear_vib_node.plots.files import (  # noqa: E402
    CSV_WHATS,
    SERIES_WHATS,
    load_series,
    plot_file,
    poincare_indices,
)
from gear_vib_node.plots.series import plot_time  # noqa: E402
from gear_vib_node.plots.stiffness import plot_fault_stiffness_grid, plot_stiffness  # noqa: E402
from gear_vib_node.plots.sweeps import plot_sweep  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
HEALTHY = ROOT / "recordings" / "healthy.mcap"
Z1 = 23


def _assert_pngs(paths: list[Path], names: list[str]) -> None:
    assert [p.name for p in paths] == names
    for p in paths:
        assert p.is_file() and p.stat().st_size > 0, p
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", p


@pytest.fixture(scope="module")
def npz_file(tmp_path_factory) -> Path:
    """0.1 s of the default run, written by the npz outlet as `gear-vib simulate` does."""
    from gear_vib_node.config.params import Params
    from gear_vib_node.runtime.offline import run_offline
    from gear_vib_node.runtime.outlets import NpzOutlet

    path = tmp_path_factory.mktemp("npz") / "run.npz"
    run_offline(Params.resolve(), 0.1, [NpzOutlet(path)])
    return path


def write_sweep(root: Path, stem: str = "speed", two_d: bool = False,
                companions: bool = True) -> Path:
    """A small synthetic speed sweep in the schema of analysis.sweep: results CSV,
    <stem>_poincare.csv and <stem>_spectra.npz."""
    speeds = np.linspace(500.0, 3000.0, 11)
    second = [0.1, 0.6] if two_d else [None]
    freq = np.linspace(0.0, 4 * 3000.0 * Z1 / 60.0, 120)
    rng = np.random.default_rng(0)
    rows, prows, values, values2, amps = [], [], [], [], []
    for ra in second:
        for n in speeds:
            f_m = n * Z1 / 60.0
            period = 1 if n < 1500 else (2 if n < 2500 else 0)
            centre = 130e-6 + 1e-9 * n
            n_pts = 20
            if period == 0:
                dte = centre + 2e-6 * rng.standard_normal(n_pts)
            else:
                dte = centre + 1e-6 * (np.arange(n_pts) % period)
            prows += [{"value": n, "value2": "" if ra is None else ra, "dte": d,
                       "dte_rate": 1e-3 * (d - centre) * 1e6} for d in dte]
            rows.append({
                "param": "operating.speed_rpm", "value": n,
                "param2": "surface.ra_um" if ra is not None else "",
                "value2": "" if ra is None else ra,
                "dte_max": dte.max() + 5e-6, "dte_min": dte.min() - 5e-6,
                "dte_rms": 3e-6, "dte_mean": centre, "dte_oloa_max": 2e-5,
                "period": period, "distinct_points": max(period, n_pts if period == 0 else 1),
                "dominant_hz": f_m, "dominant_order": 1.0, "mesh_hz": f_m,
                "lle": "" if n == speeds[0] else (20.0 if period == 0 else -30.0),
                "contact_loss": 0.0,
            })
            spec = sum(4e-6 / k * np.exp(-0.5 * ((freq - k * f_m) / 40.0) ** 2)
                       for k in range(1, 5))
            values.append(n)
            values2.append(np.nan if ra is None else ra)
            amps.append(spec)
    out = root / f"{stem}.csv"
    with open(out, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    if companions:
        with open(root / f"{stem}_poincare.csv", "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=["value", "value2", "dte", "dte_rate"])
            w.writeheader()
            w.writerows(prows)
        np.savez(root / f"{stem}_spectra.npz", value=np.array(values),
                 value2=np.array(values2), frequency=freq, amplitude=np.array(amps))
    return out


def test_npz_all(npz_file, tmp_path):
    with pytest.warns(UserWarning, match="in the transient"):  # the file starts at t = 0
        paths = plot_file(npz_file, "all", tmp_path / "figs")
    _assert_pngs(paths, ["run_time.png", "run_phase.png", "run_poincare.png", "run_fft.png"])


def test_npz_one_figure_interpolated_poincare(npz_file, tmp_path):
    with pytest.warns(UserWarning, match="in the transient"):
        paths = plot_file(npz_file, "poincare", tmp_path, poincare="interp")
    _assert_pngs(paths, ["run_poincare.png"])


def test_cli_simulated_npz(tmp_path):
    """The file exactly as `gear-vib simulate --out x.npz` writes it."""
    import subprocess

    npz = tmp_path / "cli.npz"
    subprocess.run([sys.executable, "-m", "gear_vib_node", "simulate", "--duration", "0.05",
                    "--out", str(npz), "--quiet"], check=True, cwd=ROOT)
    _assert_pngs(plot_file(npz, "fft", tmp_path), ["cli_fft.png"])


def test_mcap_all(tmp_path):
    paths = plot_file(HEALTHY, "all", tmp_path)
    _assert_pngs(paths, ["healthy_time.png", "healthy_phase.png", "healthy_poincare.png",
                         "healthy_fft.png"])


def test_sweep_csv_all(tmp_path):
    csv_path = write_sweep(tmp_path)
    paths = plot_file(csv_path, "all", tmp_path / "figs")
    _assert_pngs(paths, ["speed_bifurcation.png", "speed_waterfall.png", "speed_dte_max.png"])


def test_sweep_csv_2d(tmp_path):
    csv_path = write_sweep(tmp_path, "grid", two_d=True)
    paths = plot_file(csv_path, "all", tmp_path)
    _assert_pngs(paths, ["grid_bifurcation.png", "grid_waterfall_0.1.png",
                         "grid_waterfall_0.6.png", "grid_dte_max.png"])


def test_sweep_plot_for_cli(tmp_path):
    out = plot_sweep(write_sweep(tmp_path), tmp_path / "bif.png")
    _assert_pngs([out], ["bif.png"])


def test_sweep_without_companions(tmp_path):
    csv_path = write_sweep(tmp_path, companions=False)
    with pytest.warns(UserWarning) as caught:
        paths = plot_file(csv_path, "all", tmp_path)
    text = " ".join(str(w.message) for w in caught)
    assert "_poincare.csv: not found" in text and "_spectra.npz: not found" in text
    _assert_pngs(paths, ["speed_dte_max.png"])
    with pytest.raises(FileNotFoundError, match="_spectra.npz"):
        plot_file(csv_path, "waterfall", tmp_path)


@pytest.mark.parametrize("path_kind,what", [("npz", "waterfall"), ("npz", "bifurcation"),
                                            ("mcap", "bifurcation"), ("csv", "time"),
                                            ("csv", "fft"), ("npz", "bogus")])
def test_bad_what(npz_file, tmp_path, path_kind, what):
    path = {"npz": npz_file, "mcap": HEALTHY, "csv": None}[path_kind]
    if path is None:
        path = write_sweep(tmp_path)
    allowed = CSV_WHATS if path_kind == "csv" else SERIES_WHATS
    with pytest.raises(ValueError, match="allowed: " + ", ".join(allowed)):
        plot_file(path, what, tmp_path)
    assert not list(tmp_path.glob("*.png"))


def test_bad_extension(tmp_path):
    bad = tmp_path / "x.txt"
    bad.write_text("hello")
    with pytest.raises(ValueError, match=r"allowed: \.npz"):
        plot_file(bad, "all", tmp_path)


def test_poincare_indices_pick_nearest_sample():
    t = np.arange(1000) / 1000.0
    idx = poincare_indices(t, 0.0137)
    assert np.all(np.abs(t[idx] - np.round(t[idx] / 0.0137) * 0.0137) <= 0.0005 + 1e-12)
    assert len(idx) == int(t[-1] / 0.0137) + 1


def test_without_matplotlib(monkeypatch, tmp_path):
    """Missing matplotlib gives the install hint, not a bare ImportError."""
    for name in list(sys.modules):
        if name == "matplotlib" or name.startswith("matplotlib."):
            monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    with pytest.raises(ImportError, match=r"pip install 'gear_vib_node\[plot\]'"):
        plot_time(np.arange(3.0), np.zeros(3), tmp_path / "x.png")


def test_plot_takes_channels_and_a_time_window(tmp_path):
    """--channels stacks the time figure and gives one spectrum per channel; --start and
    --end cut every figure to the window; an unknown channel names the known ones."""
    time_png = plot_file(HEALTHY, "time", tmp_path, channels=["acc_y1", "mesh_force"],
                         start=0.4, end=0.45)
    _assert_pngs(time_png, ["healthy_time.png"])
    ffts = plot_file(HEALTHY, "fft", tmp_path, channels=["acc_y1", "mesh_force"])
    assert len(ffts) == 2 and all(p.stat().st_size > 0 for p in ffts)
    series = load_series(HEALTHY).window(0.4, 0.45)
    assert series.t[0] >= 0.4 and series.t[-1] <= 0.45 and series.t.size > 2000
    with pytest.raises(ValueError, match=r"--channels acc_q9: not in .* allowed: .*acc_y1"):
        plot_file(HEALTHY, "time", tmp_path, channels=["acc_q9"])


def test_a_file_in_the_transient_is_warned_of_before_its_poincare_map(npz_file, tmp_path):
    with pytest.warns(UserWarning, match=r"starts at t = 0 s, in the transient .*--start"):
        plot_file(npz_file, "poincare", tmp_path)
    import warnings

    with warnings.catch_warnings():  # the sample recording starts after its transient
        warnings.simplefilter("error")
        plot_file(HEALTHY, "poincare", tmp_path)


def test_plot_warnings_reach_the_user_as_one_line(npz_file, tmp_path):
    import subprocess

    res = subprocess.run([sys.executable, "-m", "gear_vib_node", "plot", str(npz_file),
                          "--what", "poincare", "--out", str(tmp_path)], cwd=ROOT,
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("gear-vib: warning: run.npz starts")
    assert "UserWarning" not in res.stderr and ".py:" not in res.stderr


def test_no_legend_covers_data(tmp_path, npz_file, monkeypatch):
    """Every figure with a legend keeps it outside every axes (issue 8: legends do not
    cover data): drawn, its box meets no axes' box."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from gear_vib_node.analysis.stiffness import stiffness_report
    from gear_vib_node.config.params import Params

    figures = []
    real_savefig = Figure.savefig

    def keep(fig, *args, **kwargs):
        figures.append(fig)
        return real_savefig(fig, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", keep)
    plot_file(HEALTHY, "time", tmp_path, channels=["acc_y1", "mesh_force"])
    plot_file(write_sweep(tmp_path, "two", two_d=True), "all", tmp_path)
    pe = Params.resolve(overrides={"mesh.stiffness_model": "potential_energy"})
    plot_stiffness(stiffness_report(pe, 20), tmp_path / "k.png")
    cracked = stiffness_report(pe.updated({"fault.crack_depth_mm": 1.0}), 20)
    plot_stiffness(cracked, tmp_path / "kf.png")
    plot_fault_stiffness_grid({"crack": cracked}, tmp_path / "grid.png")
    x = np.sin(np.linspace(0, 40 * np.pi, 4000))
    angle = np.linspace(0, 8 * np.pi, 4000)
    from gear_vib_node.dsp import indicators as ind

    plot_order_comparison({"a": ind.order_spectrum(x, angle)}, 10, tmp_path / "o.png",
                                "x")
    plot_revolution_comparison({"a": ind.synchronous_average(x, angle, 400)}, 10,
                                     tmp_path / "r.png", "x")
    checked = 0
    for fig in figures:
        renderer = FigureCanvasAgg(fig).get_renderer()
        fig.draw(renderer)
        legends = list(fig.legends) + [ax.get_legend() for ax in fig.axes if ax.get_legend()]
        for legend in legends:
            box = legend.get_window_extent(renderer)
            for ax in fig.axes:
                if ax.get_label() == "<colorbar>":
                    continue
                assert not box.overlaps(ax.get_window_extent(renderer)), fig
            checked += 1
    assert checked >= 6
