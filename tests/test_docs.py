"""The docs generated from code must match the code."""

from __future__ import annotations

from pathlib import Path

import pytest

from gear_vib_node.config.params import Params
from gear_vib_node.contract.channels import CHANNELS, CONDITION, CONDITION_KEYS, label, parse_label
from gear_vib_node.model.outputs import OUTPUTS
from gear_vib_node.pages.parameters import parameters_markdown

ROOT = Path(__file__).resolve().parents[1]


def test_parameters_md_is_current():
    text = (ROOT / "docs" / "PARAMETERS.md").read_text()
    assert text == parameters_markdown(Params.resolve()), (
        "docs/PARAMETERS.md is stale: run `gear-vib params --format markdown > "
        "docs/PARAMETERS.md`")


def test_channel_vocabulary_matches_model_outputs():
    assert list(CHANNELS)[0] == "t"
    assert tuple(CHANNELS)[1:] == OUTPUTS
    names = ["t", "dte_loa", "acc_theta2"]
    assert label(names) == "t[s],dte_loa[m],acc_theta2[rad/s^2]"
    assert [n for n, _ in parse_label(label(names))] == names


def test_readme_opens_with_the_two_commands():
    head = (ROOT / "README.md").read_text().split("## ")[0]
    assert "make run" in head and "make test" in head


def test_msgs_doc_readme_is_current():
    from gear_vib_node.pages.msgs_doc import render_readme

    text = (ROOT / "msgs_doc" / "README.md").read_text()
    assert text == render_readme(), (
        "msgs_doc/README.md is stale: run `gear-vib topics --doc > msgs_doc/README.md`")


def test_msgs_doc_qos_defaults_are_the_schema_keys():
    from gear_vib_node.config.keys import SCHEMA
    from gear_vib_node.contract.topics import load_topics

    specs = [s for s in load_topics().values() if s.kind != "clock"]
    assert all(s.qos for s in specs), "every topic but /clock declares its QoS"
    for s in specs:
        assert SCHEMA[f"qos.{s.qos_key}.reliability"].default == s.qos[0]
        assert SCHEMA[f"qos.{s.qos_key}.depth"].default == s.qos[1]
    assert {k for k in SCHEMA if k.startswith("qos.")} == {
        f"qos.{s.qos_key}.{f}" for s in specs for f in ("reliability", "depth")}


def test_msgs_doc_channels_are_known():
    from gear_vib_node.contract.channels import vocabulary
    from gear_vib_node.contract.topics import load_topics

    for spec in load_topics().values():
        for c in spec.channels:
            assert c == "frequency" or c in vocabulary(spec.kind), (
                f"{spec.name}: unknown channel {c}")


def test_reproduction_figures_exist():
    import re

    text = (ROOT / "docs" / "REPRODUCTION.md").read_text()
    images = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text)
    assert len(images) >= 5
    for rel in images:
        assert (ROOT / "docs" / rel).exists(), f"{rel}: run make reproduce"


def test_reproduction_md_numbers_are_the_runs():
    """docs/REPRODUCTION.md quotes the numbers `make reproduce` wrote to the two runs'
    results.json."""
    from gear_vib_node.pages.markers import markers
    from gear_vib_node.studies.reproduce import PAGE, numbers_table, runs_of

    begin, end = markers(PAGE)
    doc = (ROOT / "docs" / "REPRODUCTION.md").read_text()
    runs = runs_of(ROOT / "docs" / "figures")
    quoted = doc.split(begin, 1)[1].split(end, 1)[0].strip()
    assert quoted == numbers_table(*runs), "docs/REPRODUCTION.md is stale: run `make reproduce`"


def test_condition_topic_carries_every_fault_severity():
    """The condition topic's channels are the schema's live fault keys (every severity
    among them), the speed, the torque and the roughness: a new fault key cannot be left
    out of the ground truth."""
    from gear_vib_node.config.keys import SCHEMA
    from gear_vib_node.contract.topics import load_topics
    from gear_vib_node.model import faults

    spec = load_topics()["condition"]
    assert list(spec.channels) == list(CONDITION)
    live_faults = {k for k, p in SCHEMA.items() if k.startswith("fault.") and p.live}
    severities = {k for kind in faults.KINDS for k in kind.severity}
    assert severities <= live_faults == set(CONDITION_KEYS.values()) - {
        "operating.speed_rpm", "operating.pinion_torque", "surface.ra_um"}


def test_faults_md_sections_are_the_kinds_own():
    """docs/FAULTS.md's fault models are each kind's DOC, in the registry's order."""
    from gear_vib_node.model import faults
    from gear_vib_node.pages.markers import markers
    from gear_vib_node.studies.faults import MODELS_PAGE

    begin, end = markers(MODELS_PAGE)
    doc = (ROOT / "docs" / "FAULTS.md").read_text()
    quoted = doc.split(begin, 1)[1].split(end, 1)[0].strip()
    assert quoted == faults.doc_sections().strip(), (
        "docs/FAULTS.md's fault models are stale: run `make faults`")
    for kind in faults.KINDS:
        assert kind.doc.strip().splitlines()[0] in quoted


def test_faults_md_table_is_the_studys():
    """docs/FAULTS.md quotes the numbers `make faults` wrote to results.json."""
    import json

    from gear_vib_node.pages.markers import markers
    from gear_vib_node.studies.faults import PAGE, table

    BEGIN, END = markers(PAGE)
    doc = (ROOT / "docs" / "FAULTS.md").read_text()
    results = json.loads((ROOT / "docs" / "figures" / "faults" / "results.json").read_text())
    quoted = doc.split(BEGIN, 1)[1].split(END, 1)[0].strip()
    assert quoted == table(results), "docs/FAULTS.md is stale: run `make faults`"
    for name in ("stiffness_faults", "orders_healthy_cracked", "revolution_healthy_cracked",
                 "crack_trend"):
        assert f"figures/faults/{name}.png" in doc
        assert (ROOT / "docs" / "figures" / "faults" / f"{name}.png").is_file()


def test_reproduce_doc_writes_the_table_and_refuses_bad_input(tmp_path, capsys):
    """`reproduce --doc` fills a page's markers from --out and --out/pe, and answers a
    missing or partial results.json, or a page without markers, with one line (exit 2),
    leaving the page as it was."""
    import json

    from gear_vib_node.pages.markers import markers
    from gear_vib_node.studies.reproduce import PAGE, PE_FOLDER, main, numbers_table, runs_of

    runs = runs_of(ROOT / "docs" / "figures")
    out = tmp_path / "figs"
    (out / PE_FOLDER).mkdir(parents=True)
    (out / "results.json").write_text(json.dumps(runs[0]))
    page = tmp_path / "page.md"
    begin, end = markers(PAGE)
    page.write_text(f"intro\n{begin}\nold\n{end}\noutro\n")

    def refused(args: list[str], says: str) -> None:
        before = page.read_text()
        assert main(args) == 2
        err = capsys.readouterr().err
        assert says in err and err.count("\n") == 1 and "Traceback" not in err
        assert page.read_text() == before

    refused(["--out", str(out), "--doc", str(page)], "pe/results.json")
    (out / PE_FOLDER / "results.json").write_text(json.dumps({"table3": runs[1]["table3"]}))
    refused(["--out", str(out), "--doc", str(page)], "no results of fig7")
    (out / PE_FOLDER / "results.json").write_text("{")
    refused(["--out", str(out), "--doc", str(page)], "not JSON")
    (out / PE_FOLDER / "results.json").write_text(json.dumps(runs[1]))
    bare = tmp_path / "bare.md"
    bare.write_text("no markers")
    refused(["--out", str(out), "--doc", str(bare)], "no <!-- reproduction-numbers:begin")
    refused(["--set", "no.such_key=1"], "unknown parameter")

    assert main(["--out", str(out), "--doc", str(page)]) == 0
    assert page.read_text() == f"intro\n{begin}\n{numbers_table(*runs)}\n{end}\noutro\n"


README_MAX_LINES = 250


def test_readme_is_short_and_has_the_three_quick_starts():
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= README_MAX_LINES
    for start in ("subscribe to the topics", "record and load a recording",
                  "a tiny labelled dataset"):
        assert f"## Quick start: {start}" in text


def test_every_relative_link_of_the_docs_exists():
    import re

    pages = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
    missing = []
    for page in pages:
        for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", page.read_text()):
            if "://" not in target and not (page.parent / target).exists():
                missing.append(f"{page.relative_to(ROOT)}: {target}")
    assert not missing, missing


def test_the_readme_tiny_dataset_runs(tmp_path):
    """The README's third quick start: datasets/tiny.yaml gives 4 labelled members."""
    import csv

    pytest.importorskip("dask")
    from gear_vib_node.cli import main

    out = tmp_path / "tiny"
    assert main(["dataset", "--spec", str(ROOT / "datasets" / "tiny.yaml"), "--out",
                 str(out), "--workers", "1"]) == 0
    with open(out / "manifest.csv") as f:
        rows = list(csv.DictReader(f))
    assert [r["status"] for r in rows] == ["done"] * 4
    assert sorted(r["fault"] for r in rows) == ["crack", "crack", "healthy", "healthy"]
    assert {r["speed_rpm"] for r in rows} == {"800.0", "1200.0"}


def test_every_module_path_the_docs_name_exists():
    """A module named in the docs (``model/pe_tables.py``, ``bench/bench_node.py``) is in
    the package or the repository: a move updates the pages that point at it."""
    import re

    pages = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
    missing = []
    for page in pages:
        for path in set(re.findall(r"`([a-z_]+(?:/[a-z_0-9]+)*/[a-z_0-9]+\.py)", page.read_text())):
            if not ((ROOT / "gear_vib_node" / path).exists() or (ROOT / path).exists()):
                missing.append(f"{page.name}: {path}")
    assert not missing, missing


def test_the_readme_python_runs_or_compiles():
    """Every Python block of the README compiles; the loading one runs on a recording."""
    import re

    blocks = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), re.S)
    assert len(blocks) >= 2
    for block in blocks:
        compile(block, "README.md", "exec")
    loading = next(b for b in blocks if "recording import load" in b)
    pytest.importorskip("mcap")
    exec(loading.replace('"run.mcap"', repr(str(ROOT / "recordings" / "healthy.mcap"))), {})
