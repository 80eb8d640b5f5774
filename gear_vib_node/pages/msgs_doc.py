"""msgs_doc/README.md, generated from msgs_doc/topics.yaml, the schema and the channels.

``gear-vib topics --doc > msgs_doc/README.md`` regenerates it; a test fails when it is
stale, so the page and the contract the node reads cannot drift apart.
"""

from __future__ import annotations

from gear_vib_node.config.keys import SCHEMA
from gear_vib_node.config.params import Params
from gear_vib_node.contract.channels import unit, vocabulary
from gear_vib_node.contract.topics import epoch_text, layout_dims, load_topics

_CHUNK_ROWS = Params({k: p.default for k, p in SCHEMA.items()}).samples_per_chunk


def _qos(key: str) -> str:
    if key == "clock":
        return "reliable, volatile, keep last 1 (fixed)"
    rel = SCHEMA[f"qos.{key}.reliability"].default
    depth = SCHEMA[f"qos.{key}.depth"].default
    return (f"{rel}, volatile, keep last {depth} (parameters `qos.{key}.reliability`, "
            f"`qos.{key}.depth`)")


def _channel_rows(channels: tuple[str, ...], kind: str) -> list[str]:
    known = vocabulary(kind)
    rows = ["| column | channel | unit | meaning |", "|---|---|---|---|"]
    for i, c in enumerate(channels):
        meaning = "bin frequency" if c == "frequency" else known[c].description
        rows.append(f"| {i} | `{c}` | {unit(c)} | {meaning} |")
    return rows


def _example(spec) -> list[str]:
    rows = {"samples": _CHUNK_ROWS, "tacho": _CHUNK_ROWS, "condition": 1, "pulses": 1,
            "summary": len(spec.row_label.split(",")),
            "sensor": _CHUNK_ROWS // SCHEMA["sensor.decimation"].default}.get(
        spec.kind, SCHEMA["spectrum.length"].default // 2 + 1)
    d0, d1 = layout_dims(spec, rows)
    first = ", ".join(f"{c}[0]" if spec.kind != "summary" else f"rms({c})"
                      for c in spec.channels[:3])
    return [
        "```",
        "layout:",
        "  dim:",
        f"    - {{label: {d0.label}, size: {d0.size}, stride: {d0.stride}}}",
        f"    - {{label: \"{d1.label}\", size: {d1.size}, stride: {d1.stride}}}",
        "  data_offset: 0",
        f"data: [{first}, ...]   # {d0.size} rows x {d1.size} columns, row-major",
        "```",
    ]


def render_readme() -> str:
    """The whole page."""
    topics = load_topics()
    out = [
        "# gear_vib_node topics",
        "",
        "Generated from `msgs_doc/topics.yaml` by `gear-vib topics --doc`; do not edit by",
        "hand. The YAML file is the contract: the node builds its publishers and layouts from",
        "it and the tests check live messages against it.",
        "",
        "Names without a leading `/` are relative: they live under the node's namespace",
        "(`gear-vib run --ros-args -r __ns:=/gearbox1` gives `/gearbox1/dte`).",
        "",
        f"**Time epoch.** {epoch_text()}",
        "",
        "**Array layout** (every Float64MultiArray here): row-major `[row][column]`,",
        "`dim[0]` labelled `sample` (`frequency` for spectra, the statistics' names for",
        "the summary) with size = rows and",
        "stride = rows x columns, `dim[1]` labelled with the comma-separated channel names",
        "and units, e.g. `t[s],dte_loa[m]`, size = stride = columns, `data_offset` 0. The",
        "time column `t` stands in for the header MultiArray lacks. Decode in Python:",
        "",
        "```python",
        "cols = [c.split('[')[0] for c in msg.layout.dim[1].label.split(',')]",
        "table = np.asarray(msg.data).reshape(msg.layout.dim[0].size, len(cols))",
        "dte = table[:, cols.index('dte_loa')]",
        "```",
        "",
        "**QoS choices.** Sample streams are sensor data: the newest sample matters and a",
        "slow subscriber must not stall the publisher, so they are best effort (a best",
        "effort subscriber matches them; a reliable one does not). Spectra and diagnostics",
        "are few, and each one matters: reliable. All are volatile (no late-joiner replay).",
        "Messages are large (a default chunk of the acceleration stream is 2560 x 8",
        "doubles, 160 kB), so over lossy links prefer reliable or smaller `output.chunk_s`.",
        "",
    ]
    for name, spec in topics.items():
        out += [f"## `{name}`", "", spec.description, "",
                f"- type: `{spec.type}`",
                f"- QoS: {_qos(spec.qos_key)}",
                f"- rate: {spec.rate}", ""]
        if spec.channels:
            out += _channel_rows(spec.channels, spec.kind) + ["", "Example (defaults):", ""]
            out += _example(spec) + [""]
        if spec.keys:
            out += ["| key | meaning |", "|---|---|"]
            out += [f"| `{k}` | {v} |" for k, v in spec.keys] + [""]
    return "\n".join(out)
