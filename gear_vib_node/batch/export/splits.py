"""Train, validation and test splits of a dataset's members: every member in exactly one.

- ``--holdout KEY=V1,V2`` (repeatable): every member whose factor KEY is one of those
  values is in test (a member matching any holdout is). KEY is a factor of the spec, by
  its manifest column (``speed_rpm``) or its key (``operating.speed_rpm``). This is the
  domain shift papers report: train at some operating points, test at others.
- Without it, by replicate seed: the members of the last ``round(test x R)`` of the R
  replicate seeds (sorted; at least one, and never all) are in test, so every operating
  point is in each split with other noise. With one replicate there is no test split.
- ``--val F``: of the members not in test, the ``round(F x n)`` whose SHA-256 of their id
  is smallest are in validation: the same members on every run and machine, spread over
  the factors like a random draw.
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from dataclasses import dataclass

from gear_vib_node.batch.export.source import Source, same_value
from gear_vib_node.errors import UserError, shorten

SPLITS = ("train", "val", "test")
DEFAULT_TEST = 0.2  # the share of replicate seeds in test without --holdout


@dataclass(frozen=True)
class Holdout:
    """A factor's manifest column, its key, and the values (as typed) held out."""

    column: str
    key: str
    values: tuple[str, ...]


def parse_holdout(text: str, source: Source) -> Holdout:
    """``KEY=V1,V2`` against the dataset's factors and the values its members have."""
    key, sep, values = text.partition("=")
    key = key.strip()
    factors = source.factors()
    by_key = {k: c for c, k in factors.items()}
    allowed = ", ".join(f"{c} ({k})" if c != k else c for c, k in factors.items())
    if not sep or not values.strip():
        raise UserError(f"--holdout {shorten(text)}: allowed KEY=V1,V2 with KEY a factor "
                        f"({allowed or 'this dataset has none'})")
    column = key if key in factors else by_key.get(key)
    if column is None:
        raise UserError(f"--holdout {shorten(key)}: not a factor of this dataset; allowed "
                        f"{allowed or 'none: the spec has no factors'}")
    wanted = tuple(v.strip() for v in values.split(",") if v.strip())
    have = sorted({r[column] for r in source.rows}, key=_order)
    for v in wanted:
        if not any(same_value(h, v) for h in have):
            raise UserError(f"--holdout {column}={shorten(v)}: no member has that value; "
                            f"the members have {', '.join(have)}")
    return Holdout(column, factors[column], wanted)


def _order(text: str) -> tuple[int, float, str]:
    """Numbers by value, then texts."""
    try:
        return (0, float(text), "")
    except ValueError:
        return (1, 0.0, text)


def assign(source: Source, holdouts: Sequence[Holdout], val: float = 0.0,
           test: float | None = None) -> dict[str, str]:
    """Member id -> train, val or test (see the module's docstring)."""
    ids = [r["member"] for r in source.rows]
    if holdouts:
        if test is not None:
            raise UserError("--test: the share of replicate seeds in test, for a split "
                            "without --holdout; with --holdout the held-out members are test")
        in_test = {r["member"] for r in source.rows
                   if any(any(same_value(r[h.column], v) for v in h.values)
                          for h in holdouts)}
        if len(in_test) == len(ids):
            raise UserError("--holdout: holds out every member; allowed values that leave "
                            "some members to train on")
    else:
        in_test = _test_by_seed(source, DEFAULT_TEST if test is None else test)
    rest = [m for m in ids if m not in in_test]
    n_val = round(val * len(rest))
    if val > 0 and len(rest) >= 2:
        n_val = min(max(n_val, 1), len(rest) - 1)  # asked for: some, but not every one
    in_val = set(sorted(rest, key=_member_hash)[:n_val])
    return {m: "test" if m in in_test else "val" if m in in_val else "train" for m in ids}


def _test_by_seed(source: Source, share: float) -> set[str]:
    """The members of the last seeds (sorted by value) in test."""
    seeds = sorted({r.get("seed", "") for r in source.rows}, key=_order)
    if len(seeds) < 2:
        return set()  # no test split: the runner says so once everything is checked
    n = min(max(round(share * len(seeds)), 1), len(seeds) - 1)
    held = set(seeds[-n:])
    return {r["member"] for r in source.rows if r.get("seed", "") in held}


def _member_hash(member: str) -> str:
    """The order of the validation draw: SHA-256 of the id, the same everywhere."""
    return hashlib.sha256(member.encode()).hexdigest()


def counts(splits: dict[str, str]) -> dict[str, int]:
    """Members per split, in SPLITS order."""
    return {s: sum(1 for v in splits.values() if v == s) for s in SPLITS}
