"""Probability of detection from hit/miss data (numerics only, no I/O).

The way NDT qualifies an inspection (MIL-HDBK-1823A, "Nondestructive Evaluation System
Reliability Assessment", 2009, the hit/miss method): each inspected flaw of size a is
found (a hit, 1) or not (a miss, 0), and the probability of detection is a logistic
curve in log size,

    POD(a) = 1 / (1 + exp(-(b0 + b1 ln a))),

fitted by maximum likelihood (Newton-Raphson, which for a logistic model is iteratively
reweighted least squares). The covariance of (b0, b1) is the inverse of the Fisher
information at the fit. From the curve:

- a50, a90: the sizes found with probability 0.5 and 0.9, a_p = exp((logit p - b0) / b1);
- a90/95: where the one-sided 95 % lower confidence bound of the POD curve reaches 0.9.
  The bound is the Wald (delta-method) bound on the logit: eta(x) = b0 + b1 x with
  x = ln a has variance v(x) = c00 + 2 c01 x + c11 x^2, and the lower bound is
  logistic(eta(x) - z95 sqrt(v(x))), z95 = 1.645.

Degenerate data has no maximum-likelihood fit, and a number from a diverging fit would
be a lie: all hits, all misses, and separated data (every miss no larger than every hit,
where b1 grows without bound) raise ``DegenerateError`` with what can be said instead ("below
the smallest size", "not reached", "a step between two sizes"); ``summary`` turns them
into text. ``threshold`` sets the detection threshold at a false-alarm rate on healthy
values.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

Z95 = 1.6448536269514722  # the standard normal's 95th percentile (one-sided 95 %)
LOGIT90 = math.log(0.9 / 0.1)
SEARCH_DECADES = 3.0  # a90/95 is searched up to 10^3 x a90 (beyond: "not reached")


class DegenerateError(ValueError):
    """Hit/miss data without a maximum-likelihood logistic fit; ``kind`` is one of
    all_hits, all_misses, separated, not_rising, and the message says what the data shows
    instead of a number; ``short`` says it in a table's cell."""

    def __init__(self, kind: str, message: str, short: str):
        super().__init__(message)
        self.kind = kind
        self.short = short


def expit(eta: np.ndarray | float) -> np.ndarray:
    """The logistic function 1 / (1 + exp(-eta)), without overflow for large |eta|."""
    eta = np.asarray(eta, float)
    return np.where(eta >= 0, 1.0 / (1.0 + np.exp(-np.abs(eta))),
                    np.exp(-np.abs(eta)) / (1.0 + np.exp(-np.abs(eta))))


@dataclass(frozen=True)
class HitMissFit:
    """A fitted hit/miss POD curve: coefficients (b0, b1 per ln of the size's unit), their
    covariance (Fisher information inverse), the rows and the range of sizes fitted."""

    b0: float
    b1: float
    cov: np.ndarray  # 2 x 2, of (b0, b1)
    n: int
    hits: int
    a_min: float
    a_max: float
    iterations: int

    def pod(self, a: np.ndarray | float) -> np.ndarray:
        """POD at sizes ``a`` (the size's unit, > 0)."""
        return expit(self.b0 + self.b1 * np.log(a))

    def logit_sd(self, a: np.ndarray | float) -> np.ndarray:
        """Standard deviation of the fitted logit at ``a`` (delta method)."""
        x = np.log(np.asarray(a, float))
        v = self.cov[0, 0] + 2.0 * self.cov[0, 1] * x + self.cov[1, 1] * x * x
        return np.sqrt(np.maximum(v, 0.0))

    def pod_lower(self, a: np.ndarray | float, z: float = Z95) -> np.ndarray:
        """The one-sided lower confidence bound of POD at ``a`` (z = 1.645: 95 %)."""
        return expit(self.b0 + self.b1 * np.log(a) - z * self.logit_sd(a))

    def size_at(self, p: float) -> float:
        """The size found with probability ``p`` on the fitted curve (b1 > 0)."""
        return math.exp((math.log(p / (1.0 - p)) - self.b0) / self.b1)

    def lower_size_at(self, p: float = 0.9, z: float = Z95) -> float | None:
        """The smallest size above a_p where the lower bound reaches ``p`` (a90/95 for
        p = 0.9, z = 1.645); None when it does not within SEARCH_DECADES of a_p (the
        bound's spread grows with ln a as fast as the curve: too few rows)."""
        from scipy.optimize import brentq

        target = math.log(p / (1.0 - p))
        x_p = math.log(self.size_at(p))
        xs = x_p + np.linspace(0.0, SEARCH_DECADES * math.log(10.0), 4001)
        gap = self.b0 + self.b1 * xs - z * self.logit_sd(np.exp(xs)) - target
        above = np.nonzero(gap >= 0.0)[0]
        if above.size == 0:
            return None
        k = int(above[0])
        if k == 0:
            return math.exp(xs[0])
        f = lambda x: self.b0 + self.b1 * x - z * float(self.logit_sd(math.exp(x))) - target  # noqa: E731
        return math.exp(brentq(f, xs[k - 1], xs[k], xtol=1e-12))


def _checked(sizes: np.ndarray, hits: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    a = np.asarray(sizes, float).ravel()
    y = np.asarray(hits, float).ravel()
    if a.size != y.size or a.size == 0:
        raise ValueError(f"need one hit/miss per size; got {a.size} sizes, {y.size} hits")
    if not np.all(np.isfinite(a)) or np.any(a <= 0.0):
        raise ValueError("sizes must be finite and > 0 (ln a); healthy rows set the "
                         "threshold, they are not fitted")
    if not np.all((y == 0.0) | (y == 1.0)):
        raise ValueError("hits must be 0 (miss) or 1 (hit)")
    return a, y


def check_degenerate(sizes: np.ndarray, hits: np.ndarray) -> None:
    """Raise ``DegenerateError`` for all hits, all misses or separated data, either way
    (sizes in their unit, hits 0/1); return quietly when a maximum-likelihood fit exists."""
    a, y = _checked(sizes, hits)
    lo, hi = float(a.min()), float(a.max())
    if y.all():
        raise DegenerateError("all_hits", f"every flaw found: a50, a90 and a90/95 below the "
                         f"smallest size {lo:g}", f"< {lo:g} (all found)")
    if not y.any():
        raise DegenerateError("all_misses", f"no flaw found: POD not reached up to the largest "
                         f"size {hi:g}", f"not reached (> {hi:g})")
    largest_hit, smallest_miss = float(a[y == 1].max()), float(a[y == 0].min())
    if largest_hit <= smallest_miss:  # separated the wrong way: larger flaws missed
        raise DegenerateError("not_rising", f"POD falls with size: every hit at or below "
                              f"{largest_hit:g}, every miss at or above {smallest_miss:g}",
                              "not rising")
    largest_miss, smallest_hit = float(a[y == 0].max()), float(a[y == 1].min())
    if largest_miss <= smallest_hit:  # complete (<) or quasi-complete (=) separation
        raise DegenerateError("separated", f"separated: every miss at or below {largest_miss:g}, "
                         f"every hit at or above {smallest_hit:g}; POD is a step between "
                         "them (no logistic fit exists)",
                         f"step at {largest_miss:g}" if largest_miss == smallest_hit
                         else f"step {largest_miss:g}-{smallest_hit:g}")


def _log_likelihood(b: np.ndarray, x: np.ndarray, y: np.ndarray) -> float:
    eta = x @ b
    # log p = -log(1 + e^-eta), log(1 - p) = -log(1 + e^eta)
    return float(-np.sum(y * np.logaddexp(0.0, -eta) + (1.0 - y) * np.logaddexp(0.0, eta)))


def fit_hit_miss(sizes: np.ndarray, hits: np.ndarray, max_iter: int = 100,
                 tol: float = 1e-10) -> HitMissFit:
    """Maximum-likelihood logistic fit of ``hits`` (0/1) against ln ``sizes`` (> 0, any
    unit: b0 is then per that unit) by Newton-Raphson with step halving; raises
    ``DegenerateError`` when no fit exists (``check_degenerate``) or the iteration diverges."""
    a, y = _checked(sizes, hits)
    check_degenerate(a, y)
    x = np.column_stack([np.ones_like(a), np.log(a)])
    mean = y.mean()
    b = np.array([math.log(mean / (1.0 - mean)), 0.0])  # the constant POD: a safe start
    ll = _log_likelihood(b, x, y)
    converged, it = False, 0
    while not converged and it < max_iter:
        it += 1
        p = expit(x @ b)
        info = x.T @ (x * (p * (1.0 - p))[:, None])
        try:
            step = np.linalg.solve(info, x.T @ (y - p))
        except np.linalg.LinAlgError as exc:  # the weights vanished: a diverging fit
            raise DegenerateError("separated", "the fit diverged (nearly separated data); "
                                  "no POD curve", "no fit") from exc
        for _ in range(40):  # halve a step that lowers the likelihood
            trial = _log_likelihood(b + step, x, y)
            if trial >= ll - 1e-12:
                break
            step = step / 2.0
        b, ll = b + step, trial
        converged = bool(np.max(np.abs(step)) < tol * (1.0 + np.max(np.abs(b))))
    if not converged:
        raise DegenerateError("separated", f"the fit did not converge in {max_iter} iterations "
                         "(nearly separated data); no POD curve", "no fit")
    p = expit(x @ b)
    cov = np.linalg.inv(x.T @ (x * (p * (1.0 - p))[:, None]))
    return HitMissFit(float(b[0]), float(b[1]), cov, int(a.size), int(y.sum()),
                      float(a.min()), float(a.max()), it)


def threshold(healthy: np.ndarray, false_alarm: float = 0.05) -> float:
    """The detection threshold: the (1 - false_alarm) quantile of the healthy values
    (linear between order statistics), so that a share ``false_alarm`` of healthy
    members lies above it; a hit is a value above it."""
    v = np.asarray(healthy, float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        raise ValueError("no finite healthy value to set a threshold on")
    if not 0.0 < false_alarm < 1.0:
        raise ValueError(f"false_alarm must be in (0, 1); got {false_alarm}")
    return float(np.quantile(v, 1.0 - false_alarm))


def _size_text(value: float | None, a_max: float) -> str:
    if value is None:
        return "not reached"
    text = f"{value:.3g}"
    return f"{text} (> {a_max:g}, extrapolated)" if value > a_max else text


def summary(sizes: np.ndarray, hits: np.ndarray) -> dict:
    """What a POD table shows of one indicator: rows, hits, the fit (b0, b1, their
    standard errors, correlation) and a50, a90, a90/95 (numbers, None when not
    reached) with their text; for degenerate data the kind and what it shows instead."""
    a, y = _checked(sizes, hits)
    out: dict = {"n": int(a.size), "hits": int(y.sum()), "misses": int(a.size - y.sum()),
                 "a_min": float(a.min()), "a_max": float(a.max())}
    try:
        fit = fit_hit_miss(a, y)
    except DegenerateError as exc:
        return {**out, "status": exc.kind, "message": str(exc), "a50": None, "a90": None,
                "a90_95": None, "text": dict.fromkeys(("a50", "a90", "a90_95"), exc.short)}
    se = np.sqrt(np.diag(fit.cov))
    out.update({"b0": fit.b0, "b1": fit.b1, "se_b0": float(se[0]), "se_b1": float(se[1]),
                "corr_b0_b1": float(fit.cov[0, 1] / (se[0] * se[1]))})
    if fit.b1 <= 0.0:
        return {**out, "status": "not_rising", "a50": None, "a90": None, "a90_95": None,
                "message": f"POD does not rise with size (b1 = {fit.b1:.3g})",
                "text": dict.fromkeys(("a50", "a90", "a90_95"), "not rising")}
    sizes_at = {"a50": fit.size_at(0.5), "a90": fit.size_at(0.9),
                "a90_95": fit.lower_size_at(0.9)}
    return {**out, "status": "fit", "message": "", **sizes_at,
            "text": {k: _size_text(v, fit.a_max) for k, v in sizes_at.items()}}


def fit_of(result: dict) -> HitMissFit | None:
    """The fit back from a ``summary`` of a fitted curve (for plotting), else None."""
    if result.get("status") not in ("fit", "not_rising"):
        return None
    c = result["corr_b0_b1"] * result["se_b0"] * result["se_b1"]
    cov = np.array([[result["se_b0"] ** 2, c], [c, result["se_b1"] ** 2]])
    return HitMissFit(result["b0"], result["b1"], cov, result["n"], result["hits"],
                      result["a_min"], result["a_max"], 0)
