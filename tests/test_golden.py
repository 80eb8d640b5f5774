"""The outputs are bit-identical to those of 9adc240 (tests/golden/README.md)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent / "golden"))
import generate  # noqa: E402

GOLDEN = json.loads((Path(__file__).parent / "golden" / "digests.json").read_text())


@pytest.fixture(scope="module")
def made(tmp_path_factory) -> dict[str, dict[str, str]]:
    return generate.generate(tmp_path_factory.mktemp("golden"))


@pytest.mark.parametrize("output", sorted(k for k in GOLDEN if k != "cli"))
def test_output_is_bit_identical(made, output):
    want, got = GOLDEN[output], made[output]
    changed = sorted(n for n in want if got.get(n) != want[n])
    assert not changed, f"{output}: changed {changed}"
    assert sorted(got) == sorted(want), f"{output}: arrays or topics added or removed"


def test_cli_surface_kept(made):
    """Every verb, argument and parameter default of 9adc240 is still there, as it was
    (new ones may join)."""
    got = made["cli"]
    moved = sorted(k for k, v in GOLDEN["cli"].items() if got.get(k) != v)
    assert not moved, f"changed or gone: {moved}"
