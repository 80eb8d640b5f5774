"""The Foxglove and PlotJuggler layouts shipped in layouts/, generated from msgs_doc.

``python -m gear_vib_node.viewing.layouts`` (``make layouts``) writes them; a test checks
that the files in the repository are these, that they parse, and that every topic they
name is in msgs_doc. The summary's values are addressed by index (statistic x columns +
channel, msgs_doc's summary topic), computed here for the default sensors, so a layout
never points at the wrong column.

- ``layouts/foxglove.json``: Foxglove's exported-layout JSON (configById, layout tree):
  trends of the summary, the waveforms of the sensor and of the DTE and the spectrum of
  acc_y1 (array-index plots of the waveform topics: run with
  ``view.waveforms=sensor.pinion_bearing_y,dte.dte_loa,spectrum.acc_y1``), the condition
  topic, the diagnostics, and the audio (``view.audio=pinion_bearing_y``).
- ``layouts/plotjuggler.xml``: PlotJuggler's layout XML: the summary's trends.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from xml.etree import ElementTree as ET

from gear_vib_node.contract.channels import sensor_columns, unit
from gear_vib_node.contract.topics import STATISTICS
from gear_vib_node.runtime.views import summary_channels

ROOT = Path(__file__).resolve().parents[2]
LAYOUTS = ROOT / "layouts"
DEFAULT_SENSORS = sensor_columns(["pinion_bearing.y", "gear_bearing.y"], "acceleration")
WAVEFORMS = ("sensor.pinion_bearing_y", "dte.dte_loa", "spectrum.acc_y1")
# the trends worth a look first: (statistic, channel)
TRENDS = {
    "sensor RMS": [("rms", "pinion_bearing_y"), ("rms", "gear_bearing_y")],
    "sensor kurtosis": [("kurtosis", "pinion_bearing_y"), ("kurtosis", "gear_bearing_y")],
    "DTE peak-to-peak": [("peak_to_peak", "dte_loa")],
    "mesh force RMS, crest factor of acc_y1": [("rms", "mesh_force"),
                                               ("crest_factor", "acc_y1")],
}
COLOURS = ("#1f77b4", "#d62728", "#2ca02c", "#ff7f0e")


def summary_index(statistic: str, channel: str,
                  sensors: list[str] = DEFAULT_SENSORS) -> int:
    """The index in the summary's ``data`` of a statistic of a channel."""
    columns = summary_channels(sensors)
    return STATISTICS.index(statistic) * len(columns) + columns.index(channel)


def _trend_label(stat: str, channel: str) -> str:
    u = unit(channel) if stat in ("rms", "peak", "peak_to_peak") else "1"
    return f"{stat} {channel} [{u}]"


# ---- Foxglove ---------------------------------------------------------------------------
def _plot(paths: list[tuple[str, str]], title: str, x_axis: str = "timestamp") -> dict:
    return {"paths": [{"value": v, "label": label, "enabled": True,
                       "timestampMethod": "receiveTime"} for v, label in paths],
            "xAxisVal": x_axis, "showLegend": True, "legendDisplay": "floating",
            "showXAxisLabels": True, "showYAxisLabels": True, "isSynced": True,
            "foxglovePanelTitle": title}


def foxglove_layout() -> dict:
    """The Foxglove layout (exported-layout JSON)."""
    config: dict[str, dict] = {}
    for i, (title, series) in enumerate(TRENDS.items()):
        config[f"Plot!trend{i}"] = _plot(
            [(f"/summary.data[{summary_index(s, c)}]", _trend_label(s, c)) for s, c in series],
            title)
    for entry in WAVEFORMS:
        topic, _, channel = entry.partition(".")
        what = "spectrum (bin k at k fs / spectrum.length Hz)" if topic == "spectrum" \
            else "waveform of the latest chunk (sample index)"
        config[f"Plot!wave_{channel}"] = _plot(
            [(f"/waveform/{topic}/{channel}.data[:]", f"{channel} [{unit(channel)}]")],
            f"{channel}: {what}", x_axis="index")
    config["RawMessages!condition"] = {"topicPath": "/condition", "diffEnabled": False,
                                       "expansion": "all", "fontSize": 12}
    config["DiagnosticSummary!diag"] = {"topicToRender": "/diagnostics", "minLevel": 0,
                                        "pinnedIds": [], "hardwareIdFilter": "",
                                        "sortByLevel": True}
    config["Audio!audio"] = {"topic": "/audio", "volume": 0.5, "muted": False}
    trends = _column([f"Plot!trend{i}" for i in range(len(TRENDS))])
    waves = _column([f"Plot!wave_{e.partition('.')[2]}" for e in WAVEFORMS])
    side = _column(["RawMessages!condition", "DiagnosticSummary!diag", "Audio!audio"],
                   [50, 60])
    return {"configById": config, "globalVariables": {}, "userNodes": {},
            "linkedGlobalVariables": [],
            "playbackConfig": {"speed": 1, "messageOrder": "receiveTime"},
            "layout": {"direction": "row", "first": trends,
                       "second": {"direction": "row", "first": waves, "second": side,
                                  "splitPercentage": 62},
                       "splitPercentage": 36}}


def _column(ids: list[str], splits: list[float] | None = None) -> dict | str:
    """Panels stacked top to bottom, in equal parts unless ``splits`` says."""
    if len(ids) == 1:
        return ids[0]
    pct = splits[0] if splits else 100.0 / len(ids)
    return {"direction": "column", "first": ids[0],
            "second": _column(ids[1:], splits[1:] if splits else None),
            "splitPercentage": round(pct, 2)}


# ---- PlotJuggler ------------------------------------------------------------------------
def plotjuggler_layout() -> str:
    """The PlotJuggler layout XML: one plot per trend, two by two."""
    root = ET.Element("root")
    tabs = ET.SubElement(root, "tabbed_widget", name="Main Window", parent="main_window")
    tab = ET.SubElement(tabs, "Tab", tab_name="summary", containers="1")
    container = ET.SubElement(tab, "Container")
    outer = ET.SubElement(container, "DockSplitter", orientation="-", count="2",
                          sizes="0.5;0.5")
    items = list(TRENDS.items())
    for row in range(2):
        inner = ET.SubElement(outer, "DockSplitter", orientation="|", count="2",
                              sizes="0.5;0.5")
        for title, series in items[2 * row:2 * row + 2]:
            area = ET.SubElement(inner, "DockArea", name=title)
            plot = ET.SubElement(area, "plot", mode="TimeSeries", style="Lines",
                                 flip_x="false", flip_y="false")
            ET.SubElement(plot, "range", left="0", right="1", top="1", bottom="0")
            ET.SubElement(plot, "limitY")
            for (s, c), colour in zip(series, COLOURS, strict=False):
                ET.SubElement(plot, "curve", name=f"/summary/data[{summary_index(s, c)}]",
                              color=colour)
    ET.SubElement(root, "use_relative_time_offset", enabled="1")
    ET.SubElement(root, "Plugins")
    ET.indent(root)
    labels = "; ".join(f"/summary/data[{summary_index(s, c)}] = {_trend_label(s, c)}"
                       for series in TRENDS.values() for s, c in series)
    comment = f"<!-- gear_vib_node summary trends (viewer_layouts.py): {labels} -->\n"
    return comment + ET.tostring(root, encoding="unicode") + "\n"


def write(folder: Path = LAYOUTS) -> list[Path]:
    """Write both layouts into ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    fox = folder / "foxglove.json"
    fox.write_text(json.dumps(foxglove_layout(), indent=2) + "\n")
    pj = folder / "plotjuggler.xml"
    pj.write_text(plotjuggler_layout())
    return [fox, pj]


if __name__ == "__main__":
    for path in write(Path(sys.argv[1]) if len(sys.argv) > 1 else LAYOUTS):
        print(f"wrote {path}", file=sys.stderr)
