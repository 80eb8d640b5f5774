"""A real install, as a new user makes it: the wheel built from this tree, installed (not
editable) into a fresh venv, and the command line run from a folder outside the tree.

With the base dependencies alone an .npz run works and every verb that needs an extra
says so in one line; with the mcap extra, MCAP runs and info work. The compiled kernels'
cache works for the installed package: the second run compiles nothing.

The tests run in a network namespace without the package registries, so the base
dependencies come from the machine's local package index, and the mcap extra's packages
are lent by this test's own environment (a .pth file appended to the fresh venv's path:
the package itself still comes from the wheel).
"""

from __future__ import annotations

import os
import subprocess
import sys
import sysconfig
import venv
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
# one worker builds the venv and runs both tests in order: the second adds an extra
pytestmark = pytest.mark.xdist_group("install")
RUN = ["simulate", "--duration", "0.02", "--transient", "0.01", "--quiet"]


def _run(cmd: list[str], cwd: Path, timeout: float = 300, **env: str
         ) -> subprocess.CompletedProcess:
    full_env = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON")}
    full_env.update(env)
    return subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=timeout,
                          env=full_env)


def _one_line_hint(res: subprocess.CompletedProcess, extra: str) -> None:
    """Exit 2 and a single line on stderr naming the extra's install command."""
    assert res.returncode == 2, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in res.stderr, res.stderr
    assert lines[0].startswith("gear-vib: error:")
    assert f"pip install 'gear_vib_node[{extra}]'" in lines[0], lines[0]


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> tuple[Path, Path, Path]:
    """(the venv's gear-vib, its python, the wheel) with the wheel of this tree installed,
    base dependencies only. Each test runs in its own folder outside the tree."""
    tmp = tmp_path_factory.mktemp("install")
    before = {p.name for p in ROOT.iterdir()}
    built = _run([sys.executable, "-m", "pip", "wheel", str(ROOT), "--no-deps",
                  "--no-build-isolation", "-w", str(tmp / "wheels")], cwd=tmp)
    assert built.returncode == 0, built.stderr
    assert {p.name for p in ROOT.iterdir()} == before, "the build left files in the tree"
    (wheel,) = (tmp / "wheels").glob("gear_vib_node-*.whl")
    venv.EnvBuilder(with_pip=True).create(tmp / "venv")
    python = tmp / "venv" / "bin" / "python"
    got = _run([str(python), "-m", "pip", "install", "-q", str(wheel)], cwd=tmp, timeout=600)
    assert got.returncode == 0, got.stderr
    return tmp / "venv" / "bin" / "gear-vib", python, wheel


def test_the_base_install_runs_npz_and_names_missing_extras(installed, tmp_path):
    gear_vib, python, _ = installed
    version = _run([str(gear_vib), "--version"], cwd=tmp_path)
    assert version.returncode == 0 and version.stdout.startswith("gear-vib 0."), version
    params = _run([str(gear_vib), "params", "--format", "json"], cwd=tmp_path)
    assert params.returncode == 0 and '"operating.speed_rpm"' in params.stdout, params.stderr
    page = _run([str(gear_vib), "topics", "--doc"], cwd=tmp_path)
    assert page.returncode == 0 and page.stdout.startswith("# gear_vib_node topics"), page
    contract = _run([str(python), "-c", "from gear_vib_node.contract.topics import "
                     "TOPICS_FILE; print(TOPICS_FILE)"], cwd=tmp_path)
    assert "site-packages/gear_vib_node/msgs_doc" in contract.stdout, contract
    _one_line_hint(_run([str(gear_vib), "topics"], cwd=tmp_path), "ros")
    _one_line_hint(_run([str(gear_vib), "run"], cwd=tmp_path), "ros")
    _one_line_hint(_run([str(gear_vib), *RUN, "--out", "a.mcap"], cwd=tmp_path), "mcap")

    first = _run([str(gear_vib), *RUN, "--out", "a.npz"], cwd=tmp_path, timeout=600)
    assert first.returncode == 0, first.stderr
    second = _run([str(gear_vib), *RUN, "--out", "b.npz"], cwd=tmp_path, NUMBA_DEBUG_CACHE="1")
    assert second.returncode == 0, second.stderr
    assert "data loaded from" in second.stdout, "the kernels did not come from the cache"
    assert "data saved to" not in second.stdout, "the second run compiled kernels again"
    # a kernel compiled in this process and the same kernel loaded from the cache agree
    # to the last bit, or sweep and dataset workers would disagree with each other
    fresh, cached = (np.load(tmp_path / name) for name in ("a.npz", "b.npz"))
    arrays = set(fresh.files) - {"start_time_ns"}  # the runs started at different times
    assert arrays == set(cached.files) - {"start_time_ns"} and "dte_loa" in arrays
    for name in sorted(arrays):
        assert fresh[name].tobytes() == cached[name].tobytes(), name
    _one_line_hint(_run([str(gear_vib), "plot", "a.npz", "--out", "f"], cwd=tmp_path), "plot")


def test_the_mcap_extra_records_and_reads(installed, tmp_path):
    gear_vib, python, _ = installed
    site = _run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                cwd=tmp_path).stdout.strip()
    (Path(site) / "zz_lent_extras.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    where = _run([str(python), "-c", "import gear_vib_node, mcap; print(gear_vib_node.__file__)"],
                 cwd=tmp_path)
    assert where.returncode == 0 and where.stdout.startswith(site), where
    made = _run([str(gear_vib), *RUN, "--out", "a.mcap"], cwd=tmp_path, timeout=600)
    assert made.returncode == 0, made.stderr
    info = _run([str(gear_vib), "info", "a.mcap"], cwd=tmp_path)
    assert info.returncode == 0 and "/dte" in info.stdout, info.stderr
    loaded = _run([str(python), "-c", "from gear_vib_node.recording import load; "
                   "r = load('a.mcap'); print(len(r.topics['/dte']['t']))"], cwd=tmp_path)
    assert loaded.returncode == 0 and int(loaded.stdout) == 1024, loaded.stderr
