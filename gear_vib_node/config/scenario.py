"""Scenarios: a timeline of live parameter changes at simulated times (no I/O but reading
the file; the simulation applies them, simulation.py).

The file (YAML, read bounded by paramfiles):

    end: hold                 # hold | loop | stop
    steps:
      - at: 0.0               # simulated seconds, never decreasing
        set: {operating.speed_rpm: 600, operating.pinion_torque: 50}
      - at: 1.0
        ramp: {operating.speed_rpm: 1800}
        over: 20.0            # seconds; linear
      - at: 30.0
        hold: true            # nothing changes (a marker; optional)

Any live key may be set or ramped (``gear-vib params`` marks them). A ``set`` takes effect
from the first output sample at or after ``at``. A ``ramp`` goes linearly from the value
in force to the target over ``over`` seconds: exactly for the speed (the pinion's
acceleration enters the equations) and the torque; in ``scenario.ramp_steps`` equal steps
for every other key (each step rebuilds what the key feeds: a crack's stiffness tables).
A speed ``set`` ramps at ``operating.speed_ramp_rpm_per_s`` when that is not 0, as a live
change does. At the end of the steps (the last ``at`` plus its ``over``): ``hold`` keeps
the values, ``loop`` starts the steps again (their times shifted by the timeline's
length), ``stop`` ends the run.

Validation refuses, before anything runs and naming the entry and the key: an unknown or
read-only key, a value out of its range, a ramp of a key that is not a number, times that
go backwards, a negative or zero ``over``, an entry with nothing or two things to do.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from gear_vib_node.config.keys import SCHEMA
from gear_vib_node.config.params import Params, suggest
from gear_vib_node.errors import ParamError, shorten
from gear_vib_node.model.feasibility import check as feasible
from gear_vib_node.schema.tree import flatten

ENDS = ("hold", "loop", "stop")
MAX_STEPS = 10_000
# YAML values per step the reader allows a scenario: a step of one change is 7 (its
# mapping, at and its time, the verb and its mapping, the key and its value); 16 leaves
# room for a few keys a step, so the step limit, not the reader's, is the one that applies
NODES_PER_STEP = 16


@dataclass(frozen=True)
class Action:
    """One change at time ``t`` (s): set ``values`` (key -> value), or ramp them from the
    values in force to these targets over ``over`` s."""

    t: float
    values: dict[str, Any]
    over: float = 0.0
    entry: int = 0  # the step it comes from (1-based), for messages

    @property
    def is_ramp(self) -> bool:
        return self.over > 0.0


@dataclass(frozen=True)
class Scenario:
    """A validated timeline: actions sorted by time, its length and what happens after."""

    actions: tuple[Action, ...]
    end: str
    length: float  # s: the last step's end
    source: str = ""
    text: str = ""  # the file as read, kept with every output

    def actions_between(self, t_lo: float, t_hi: float) -> list[Action]:
        """The actions with t_lo <= t < t_hi, looped when ``end`` is ``loop``."""
        if self.end != "loop" or self.length <= 0.0:
            return [a for a in self.actions if t_lo <= a.t < t_hi]
        out = []
        first = max(int(math.floor(t_lo / self.length)) - 1, 0)
        n = first
        while n * self.length < t_hi:
            shift = n * self.length
            out += [Action(a.t + shift, a.values, a.over, a.entry) for a in self.actions
                    if t_lo <= a.t + shift < t_hi]
            n += 1
        return sorted(out, key=lambda a: a.t)

    @property
    def stop_at(self) -> float | None:
        """The simulated time the run ends (``end: stop``), else None."""
        return self.length if self.end == "stop" else None


def scenario_of(params: Params) -> Scenario | None:
    """The scenario of ``scenario.file`` (None when it is empty)."""
    path = params["scenario.file"]
    return load_scenario(path, params) if path else None


def load_scenario(path: str | Path, params: Params) -> Scenario:
    """Read and validate a scenario file against ``params`` (the run's set)."""
    from gear_vib_node.schema.yaml_input import parse, read_text

    text = read_text(path, "scenario")
    doc = parse(text, str(path), MAX_STEPS * NODES_PER_STEP)
    return parse_scenario(doc, params, str(path), text)


def parse_scenario(doc: Any, params: Params, source: str = "scenario",
                   text: str = "") -> Scenario:
    """A Scenario from the parsed YAML ``doc``; ParamError naming the entry and the key."""
    if not isinstance(doc, dict):
        raise ParamError(f"{source}: a scenario is a mapping with 'steps' (and 'end')")
    unknown = set(doc) - {"end", "steps"}
    if unknown:
        raise ParamError(f"{source}: unknown field {shorten(sorted(map(str, unknown))[0])}; "
                         "allowed: end, steps")
    end = doc.get("end", "hold")
    if end not in ENDS:
        raise ParamError(f"{source}: end: {shorten(end)}; allowed: {', '.join(ENDS)}")
    steps = doc.get("steps")
    if not isinstance(steps, list) or not steps:
        raise ParamError(f"{source}: 'steps' must be a non-empty list of entries")
    if len(steps) > MAX_STEPS:
        raise ParamError(f"{source}: {len(steps)} steps; allowed at most {MAX_STEPS}")
    actions: list[Action] = []
    state = params
    t_prev = 0.0
    length = 0.0
    for i, step in enumerate(steps, start=1):
        where = f"{source}: step {i}"
        action, state = _entry(step, where, i, state, t_prev)
        t_prev = action.t
        length = max(length, action.t + action.over)
        if action.values:
            actions.append(action)
    return Scenario(tuple(actions), end, length, source, text)


def _entry(step: Any, where: str, index: int, state: Params, t_prev: float
           ) -> tuple[Action, Params]:
    """One step's Action, and the parameters in force after it (to check the next)."""
    if not isinstance(step, dict):
        raise ParamError(f"{where}: an entry is a mapping with 'at' and one of set, ramp, "
                         "hold")
    extra = set(step) - {"at", "set", "ramp", "over", "hold"}
    if extra:
        raise ParamError(f"{where}: unknown field {shorten(sorted(map(str, extra))[0])}; "
                         "allowed: at, set, ramp (with over), hold")
    t = _seconds(step.get("at"), f"{where}: at", lo=0.0)
    if t < t_prev:
        raise ParamError(f"{where}: at {t:g} s is before the previous step's {t_prev:g} s; "
                         "allowed: times that never decrease")
    kinds = [k for k in ("set", "ramp", "hold") if k in step]
    if len(kinds) != 1:
        raise ParamError(f"{where}: needs exactly one of set, ramp, hold; got "
                         f"{', '.join(kinds) or 'none'}")
    if kinds[0] == "hold":
        if "over" in step:
            raise ParamError(f"{where}: 'over' belongs to a ramp")
        return Action(t, {}, entry=index), state
    values = step[kinds[0]]
    if not isinstance(values, dict) or not values:
        raise ParamError(f"{where}: {kinds[0]} takes a mapping of keys to values")
    changes = _checked(flatten(values), where, ramp=kinds[0] == "ramp")
    over = 0.0
    if kinds[0] == "ramp":
        over = _seconds(step.get("over"), f"{where}: over", lo=0.0, lo_open=True)
    elif "over" in step:
        raise ParamError(f"{where}: 'over' belongs to a ramp")
    try:
        state = state.updated(changes)
        feasible(state)
    except ParamError as exc:
        raise ParamError(f"{where}: {exc}") from None
    return Action(t, changes, over, index), state


def _checked(values: dict[str, Any], where: str, ramp: bool) -> dict[str, Any]:
    """Keys that exist and are live, values coerced and in range."""
    out = {}
    for key, raw in values.items():
        if key not in SCHEMA:
            raise ParamError(f"{where}: unknown parameter {shorten(key)}.{suggest(key)}")
        spec = SCHEMA[key]
        if not spec.live:
            raise ParamError(f"{where}: {key} is read-only (set when the run starts); a "
                             "scenario schedules live keys only (gear-vib params marks them)")
        if ramp and spec.type not in ("float", "int"):
            raise ParamError(f"{where}: {key} is a {spec.type}; only numbers can be ramped "
                             "(set it instead)")
        try:
            value = spec.coerce(raw)
            spec.check(value)
        except ParamError as exc:
            raise ParamError(f"{where}: {exc}") from None
        out[key] = value
    return out


def _seconds(value: Any, what: str, lo: float, lo_open: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParamError(f"{what}: {shorten(value)} is not a time in seconds")
    v = float(value)
    if not math.isfinite(v) or v < lo or (lo_open and v == lo):
        bound = "(0" if lo_open else "[0"
        raise ParamError(f"{what}: {v:g} s is out of range; allowed {bound}, inf) s, finite")
    return v
