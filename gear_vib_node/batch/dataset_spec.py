"""A dataset's spec (YAML, docs/DATASETS.md): a base (preset, parameter files, parameters,
scenario), cases, factors and replicates, read and checked; every error names the entry at
fault.

A case is a named set of parameters (a class of a classifier: a fault at a size, or none):
the cases are crossed with the factors like one more factor, the slowest, so that classes
that are not a grid of one key (healthy, an outer-race defect at three widths, an
unbalance) need not be crossed with each other.

A factor is a grid of values or a random draw (uniform, log-uniform or choice, with a
count and a seed: the draw comes from a counter-based generator keyed by that seed and the
factor, so the members are the same on every machine). A replicate sets every seed key
(the sensor noise, the random load, the pitting layout) to its seed.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from gear_vib_node import __version__
from gear_vib_node.config.keys import SCHEMA
from gear_vib_node.config.params import Params, suggest
from gear_vib_node.errors import ParamError, shorten
from gear_vib_node.schema.tree import flatten

SPEC_KEYS = ("base", "cases", "factors", "replicates", "duration_s", "transient_s", "start_time",
             "topics", "channels", "format")
BASE_KEYS = ("preset", "params_files", "parameters", "scenario")
DISTRIBUTIONS = ("uniform", "log_uniform", "choice")
FORMATS = ("mcap", "npz")
SEED_KEYS = tuple(k for k, p in SCHEMA.items() if k.endswith("seed") and p.type == "int")
MAX_MEMBERS = 100_000
MAX_COUNT = 10_000
DEFAULT_START = "2026-01-01T00:00:00Z"  # every member's t = 0: fixed, so files repeat
DRAWS = 4  # randomness source tag of the factors' draws (see randomness.py)


def spec_error(where: str, problem: str) -> ParamError:
    return ParamError(f"dataset spec: {where}: {problem}")


# ---- the spec ---------------------------------------------------------------------------
@dataclass(frozen=True)
class Factor:
    """One factor: a parameter key and its values (a grid, or drawn)."""

    key: str
    values: tuple[Any, ...]

    @classmethod
    def of(cls, key: str, raw: Any, index: int) -> Factor:
        """A factor from its spec entry: a list (grid) or a mapping with one distribution,
        ``count`` and ``seed``; ``index`` keys its random draw."""
        if key not in SCHEMA:
            raise spec_error(f"factors.{shorten(key)}", f"not a parameter.{suggest(key)}")
        if isinstance(raw, Mapping):
            values = _draw(key, raw, index)
        elif isinstance(raw, list) and raw:
            values = raw
        else:
            raise spec_error(f"factors.{key}", f"{shorten(raw)}; allowed a non-empty list "
                              "of values, or {uniform: [lo, hi], count: n, seed: s} "
                              "(also log_uniform, choice)")
        return cls(key, tuple(_value(key, v, f"factors.{key}") for v in values))


def _value(key: str, raw: Any, where: str) -> Any:
    """``raw`` as a value of ``key`` (coerced to its type and checked against its range)."""
    spec = SCHEMA[key]
    if spec.type in ("float", "int", "float_list") and isinstance(raw, str):
        raise spec_error(where, f"{shorten(raw)} is text; allowed numbers for a {spec.type} "
                          "key (write 800, not \"800\")")
    try:
        value = spec.coerce(raw)
        spec.check(value)
    except ParamError as exc:
        raise spec_error(where, str(exc)) from exc
    return value


@dataclass(frozen=True)
class Case:
    """One case: its name (a label of the manifest) and the parameters it sets."""

    name: str
    values: dict


def _cases(raw: Any, factors: tuple[Factor, ...]) -> tuple[Case, ...]:
    """The ``cases`` entry: a mapping of names to parameters (nested or dotted, possibly
    none: the base itself). A case may not set a factor's key (which of the two would
    hold?) nor a seed key (the replicates set those)."""
    if raw is None:
        return ()
    if not isinstance(raw, Mapping) or not raw:
        raise spec_error("cases", f"{shorten(raw)}; allowed a mapping of names to "
                          "parameters, e.g. {healthy: {}, outer: {fault.bearing_location: "
                          "outer}}")
    factor_keys = {f.key for f in factors}
    out = []
    for name, body in raw.items():
        if not isinstance(name, str) or not name:
            raise spec_error("cases", f"{shorten(name)}; allowed a name (text) for each case")
        where = f"cases.{name}"
        if not isinstance(body, (Mapping, type(None))):
            raise spec_error(where, f"{shorten(body)}; allowed a mapping of parameter keys "
                              "(nested or dotted), or {} for the base itself")
        try:
            flat = flatten(body or {}, strict=True)
        except ParamError as exc:
            raise spec_error(where, str(exc)) from exc
        values = {}
        for key, v in flat.items():
            if key not in SCHEMA:
                raise spec_error(where, f"unknown parameter {shorten(key)}.{suggest(key)}")
            if key in SEED_KEYS:
                raise spec_error(f"{where}.{key}", "a seed key; allowed in replicates.keys "
                                  "or factors, which set the seeds")
            if key in factor_keys:
                raise spec_error(f"{where}.{key}", "a factor's key too; allowed in one of "
                                  "the two")
            values[key] = _value(key, v, f"{where}.{key}")
        out.append(Case(name, values))
    return tuple(out)


def _draw(key: str, raw: Mapping[str, Any], index: int) -> list:
    """``count`` values of one distribution, from the counter-based generator of ``seed``."""
    from gear_vib_node.model.randomness import generator

    where = f"factors.{key}"
    kinds = [d for d in DISTRIBUTIONS if d in raw]
    extra = set(raw) - {*DISTRIBUTIONS, "count", "seed"}
    if len(kinds) != 1 or extra:
        raise spec_error(where, f"keys {sorted(map(str, raw))}; allowed one of "
                          f"{', '.join(DISTRIBUTIONS)}, with count and seed")
    kind = kinds[0]
    count = _int_in(f"{where}.count", raw.get("count"), 1, MAX_COUNT)
    seed = _int_in(f"{where}.seed", raw.get("seed", 0), 0, 2**31 - 1)
    rng = generator(seed, DRAWS, index)
    arg = raw[kind]
    if kind == "choice":
        if not isinstance(arg, list) or not arg:
            raise spec_error(f"{where}.choice", f"{shorten(arg)}; allowed a non-empty list")
        return [arg[i] for i in rng.integers(0, len(arg), count)]
    if SCHEMA[key].type not in ("float", "int"):
        raise spec_error(where, f"{kind} needs a number key; {key} is a {SCHEMA[key].type}")
    lo, hi = _bounds(f"{where}.{kind}", arg, positive=kind == "log_uniform")
    u = rng.random(count)
    x = lo + (hi - lo) * u if kind == "uniform" else lo * (hi / lo) ** u
    if SCHEMA[key].type == "int":
        x = np.floor(x)  # uniform over the integers lo .. hi - 1, like numpy's integers
    return [float(v) for v in x]


def _int_in(where: str, raw: Any, lo: int, hi: int) -> int:
    if isinstance(raw, bool) or not isinstance(raw, int) or not lo <= raw <= hi:
        raise spec_error(where, f"{shorten(raw)}; allowed an integer in [{lo}, {hi}]")
    return raw


def _bounds(where: str, raw: Any, positive: bool) -> tuple[float, float]:
    ok = (isinstance(raw, list) and len(raw) == 2
          and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in raw))
    if ok:
        lo, hi = float(raw[0]), float(raw[1])
        ok = math.isfinite(lo) and math.isfinite(hi) and lo < hi and (lo > 0 or not positive)
    if not ok:
        need = "0 < lo < hi" if positive else "lo < hi, finite"
        raise spec_error(where, f"{shorten(raw)}; allowed [lo, hi] with {need}")
    return lo, hi


@dataclass(frozen=True)
class DatasetSpec:
    """A dataset spec, read and checked: what every member shares and what varies."""

    source: Path
    raw: dict  # the spec as read (for dataset.json and the hash)
    files_text: dict  # path -> text of each file the spec names (params files, scenario)
    preset: str | None
    params_files: tuple[str, ...]
    parameters: dict
    factors: tuple[Factor, ...]
    seeds: tuple[int, ...]
    seed_keys: tuple[str, ...]
    cases: tuple[Case, ...]
    duration_s: float
    transient_s: float
    start_ns: int
    topics: tuple[str, ...]
    channels: tuple[str, ...]
    format: str

    @classmethod
    def read(cls, path: str | Path) -> DatasetSpec:
        """Read and check a spec file; raises ParamError naming the entry at fault."""
        from gear_vib_node.schema.yaml_input import load_mapping

        path = Path(path)
        raw = dict(load_mapping(path, "dataset spec"))
        return cls.of(raw, path)

    @classmethod
    def of(cls, raw: dict, source: Path) -> DatasetSpec:
        """A spec from its mapping; paths in it are relative to ``source``'s folder."""
        from gear_vib_node.config.rules import check_record_topics
        from gear_vib_node.config.runmeta import parse_start_time
        from gear_vib_node.runtime.resources import check_duration

        unknown = [k for k in raw if k not in SPEC_KEYS]
        if unknown:
            raise spec_error(shorten(unknown[0]), f"unknown entry; allowed "
                              f"{', '.join(SPEC_KEYS)}")
        base = raw.get("base") or {}
        if not isinstance(base, Mapping) or set(base) - set(BASE_KEYS):
            raise spec_error("base", f"{shorten(base)}; allowed a mapping of "
                              f"{', '.join(BASE_KEYS)}")
        here = source.parent
        files_text: dict[str, str] = {}
        params_files = tuple(str(_named_file(here, f, "base.params_files", files_text))
                             for f in _as_list(base.get("params_files", []),
                                               "base.params_files"))
        parameters = _parameters(base.get("parameters") or {})
        if base.get("scenario"):
            parameters["scenario.file"] = str(_named_file(here, base["scenario"],
                                                          "base.scenario", files_text))
        factors_raw = raw.get("factors") or {}
        if not isinstance(factors_raw, Mapping):
            raise spec_error("factors", "allowed a mapping of parameter keys to values")
        factors = tuple(Factor.of(str(k), v, i) for i, (k, v) in enumerate(factors_raw.items()))
        cases = _cases(raw.get("cases"), factors)
        seeds, seed_keys = _replicates(raw.get("replicates") or {})
        seed_keys = _seed_keys_beside(factors, seed_keys, "replicates" in raw
                                      and "keys" in (raw.get("replicates") or {}))
        for name, allow_zero in (("duration_s", False), ("transient_s", True)):
            value = raw.get(name, 1.0 if name == "duration_s" else 0.3)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise spec_error(name, f"{shorten(value)}; allowed a number of seconds")
            check_duration(f"dataset spec: {name}", float(value), allow_zero)
        try:
            start_ns = parse_start_time(str(raw.get("start_time", DEFAULT_START)))
        except ValueError as exc:
            raise spec_error("start_time", str(exc)) from exc
        topics = tuple(_as_list(raw.get("topics", []), "topics"))
        try:
            check_record_topics(list(topics))
        except ParamError as exc:
            raise spec_error("topics", str(exc).removeprefix("record.topics: ")) from exc
        fmt = raw.get("format", "mcap")
        if fmt not in FORMATS:
            raise spec_error("format", f"{shorten(fmt)}; allowed {', '.join(FORMATS)}")
        channels = tuple(_as_list(raw.get("channels", []), "channels"))
        if channels and fmt != "npz":
            raise spec_error("channels", "applies to format npz (an MCAP member keeps "
                              "msgs_doc's layouts: choose its topics instead)")
        if not any(raw.get(k) for k in ("base", "cases", "factors", "replicates")):
            raise spec_error("(the whole spec)", "empty: no base, cases, factors or "
                              "replicates; allowed a spec as in docs/DATASETS.md")
        spec = cls(source, raw, files_text, base.get("preset"), params_files, parameters,
                   factors, seeds, seed_keys, cases, float(raw.get("duration_s", 1.0)),
                   float(raw.get("transient_s", 0.3)), start_ns, topics, channels, fmt)
        spec._check_size()
        return spec

    def _check_size(self) -> None:
        n = self.member_count
        if n > MAX_MEMBERS:
            raise spec_error("factors", f"{n} members; allowed at most {MAX_MEMBERS}")

    @property
    def member_count(self) -> int:
        """Members: the cases (one without) times the product of the factors' value
        counts times the replicates."""
        return (max(len(self.cases), 1) * math.prod(len(f.values) for f in self.factors)
                * len(self.seeds))

    @property
    def digest(self) -> str:
        """A short hash (16 hex digits) of the spec, the files it names and the version."""
        body = {"spec": self.raw, "files": self.files_text, "version": package_version()}
        text = json.dumps(body, sort_keys=True, separators=(",", ":"), default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def base_params(self) -> Params:
        """The parameters every member starts from."""
        return Params.resolve(self.preset, self.params_files, self.parameters)


def _as_list(raw: Any, where: str) -> list[str]:
    if isinstance(raw, str):
        raw = [raw]
    if not isinstance(raw, list) or not all(isinstance(v, str) for v in raw):
        raise spec_error(where, f"{shorten(raw)}; allowed a list of names")
    return raw


def _named_file(here: Path, name: Any, where: str, texts: dict[str, str]) -> Path:
    """A file the spec names (relative to the spec's folder), read for the hash."""
    from gear_vib_node.schema.yaml_input import read_text

    if not isinstance(name, str) or not name:
        raise spec_error(where, f"{shorten(name)}; allowed a file name")
    path = (here / name).resolve()
    texts[name] = read_text(path, f"dataset spec {where}")
    return path


def _parameters(raw: Any) -> dict[str, Any]:
    if not isinstance(raw, Mapping):
        raise spec_error("base.parameters", "allowed a mapping of keys (nested or dotted)")
    try:
        flat = flatten(raw, strict=True)
    except ParamError as exc:
        raise spec_error("base.parameters", str(exc)) from exc
    for key in flat:
        if key not in SCHEMA:
            raise spec_error("base.parameters", f"unknown parameter {shorten(key)}."
                              f"{suggest(key)}")
    return dict(flat)


def _replicates(raw: Any) -> tuple[tuple[int, ...], tuple[str, ...]]:
    """(seeds, seed keys) of ``replicates: {count, first_seed | seeds, keys}``."""
    allowed = {"count", "first_seed", "seeds", "keys"}
    if not isinstance(raw, Mapping) or set(raw) - allowed:
        raise spec_error("replicates", f"{shorten(raw)}; allowed a mapping of "
                          f"{', '.join(sorted(allowed))}")
    if "seeds" in raw:
        seeds = raw["seeds"]
        if not isinstance(seeds, list) or not seeds or "count" in raw:
            raise spec_error("replicates.seeds", "allowed a non-empty list of seeds "
                              "(without count)")
        seeds = [_int_in("replicates.seeds", s, 0, 2**31 - 1) for s in seeds]
        if len(set(seeds)) != len(seeds):
            raise spec_error("replicates.seeds", "a seed is given twice")
    else:
        count = _int_in("replicates.count", raw.get("count", 1), 1, MAX_COUNT)
        first = _int_in("replicates.first_seed", raw.get("first_seed", 0), 0,
                        2**31 - 1 - count)
        seeds = list(range(first, first + count))
    keys = _as_list(raw.get("keys", list(SEED_KEYS)), "replicates.keys")
    bad = [k for k in keys if k not in SEED_KEYS]
    if bad:
        raise spec_error("replicates.keys", f"{shorten(bad[0])} is not a seed key; allowed "
                          f"{', '.join(SEED_KEYS)}")
    return tuple(seeds), tuple(keys)


def _seed_keys_beside(factors: tuple[Factor, ...], seed_keys: tuple[str, ...],
                      named: bool) -> tuple[str, ...]:
    """The seed keys the replicates set, beside the factors: a factor on a seed key
    takes that key from the replicates (which would set it to the replicate's seed and
    make members of different labels identical). A key both a factor and named in
    replicates.keys is a conflict."""
    on_seeds = [f.key for f in factors if f.key in seed_keys]
    if on_seeds and named:
        raise spec_error(f"factors.{on_seeds[0]}", "a seed key that replicates.keys sets "
                          "too; allowed one of the two (drop it from replicates.keys, or "
                          "from factors)")
    return tuple(k for k in seed_keys if k not in on_seeds)


def package_version() -> str:
    """The version of gear_vib_node that makes the files (stored in each of them)."""
    return __version__
