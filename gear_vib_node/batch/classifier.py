"""A baseline fault classifier in numpy: nearest centroid on standardised features.

The diagnostics benchmark (docs/DIAGNOSTICS.md) asks whether the data carries the faults,
not how clever a classifier can be: the simplest one that a reader can check by hand.
Each class is the mean of its training rows after every feature is standardised with the
training rows' mean and spread; a row belongs to the class whose mean is nearest
(Euclidean). Nothing is fitted to the rows tested.

Two helpers the studies share: each feature taken against a monitoring baseline (the
median of reference rows, e.g. the healthy training members at the same speed), and
held-out predictions with one classifier per group of rows (e.g. per speed).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class NearestCentroid:
    """A fitted nearest-centroid classifier: the classes, their centroids (standardised
    units) and the standardisation (mean, spread) of each feature."""

    classes: tuple
    centroids: np.ndarray  # (classes, features)
    mean: np.ndarray
    scale: np.ndarray

    @classmethod
    def fit(cls, x: np.ndarray, y: Sequence) -> NearestCentroid:
        """Fit on rows ``x`` (samples, features) with labels ``y``. A feature that is the
        same on every training row carries nothing: its spread is taken as 1."""
        x = np.asarray(x, float)
        y = np.asarray(y)
        if x.ndim != 2 or x.shape[0] != y.size or x.shape[0] < 2:
            raise ValueError(f"need rows x features and a label per row; got {x.shape} and "
                             f"{y.size} labels")
        if not np.all(np.isfinite(x)):
            raise ValueError("features must be finite")
        mean = x.mean(axis=0)
        scale = x.std(axis=0)
        scale[scale == 0.0] = 1.0
        z = (x - mean) / scale
        classes = tuple(sorted(set(y.tolist())))
        centroids = np.array([z[y == c].mean(axis=0) for c in classes])
        return cls(classes, centroids, mean, scale)

    def predict(self, x: np.ndarray) -> np.ndarray:
        """The class of each row of ``x``."""
        z = (np.asarray(x, float) - self.mean) / self.scale
        d = ((z[:, None, :] - self.centroids[None, :, :]) ** 2).sum(axis=2)
        return np.array(self.classes)[np.argmin(d, axis=1)]


def confusion(y_true: Sequence, y_pred: Sequence, classes: Sequence) -> np.ndarray:
    """Counts: row = the true class, column = the predicted class, in ``classes``' order."""
    index = {c: i for i, c in enumerate(classes)}
    out = np.zeros((len(classes), len(classes)), dtype=int)
    for t, p in zip(y_true, y_pred, strict=True):
        out[index[t], index[p]] += 1
    return out


def accuracy(y_true: Sequence, y_pred: Sequence) -> float:
    """The fraction of rows predicted right."""
    t, p = np.asarray(y_true), np.asarray(y_pred)
    if t.size == 0:
        raise ValueError("no rows to score")
    return float(np.mean(t == p))


def against_baseline(x: np.ndarray, groups: Sequence, reference: np.ndarray,
                     signed: np.ndarray) -> np.ndarray:
    """Each feature of ``x`` (rows, features) against a baseline per group of rows (a key
    per row, e.g. its operating point): the median of that group's ``reference`` rows
    (a mask). A feature is the log of its ratio to the baseline, or where ``signed`` (a
    mask of features: those that may be negative or are in dB already) the difference."""
    keys = list(groups)
    out = np.empty_like(x)
    for g in dict.fromkeys(keys):
        rows = np.array([k == g for k in keys])
        ref = np.median(x[rows & reference], axis=0)
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.log(np.abs(x[rows]) / np.abs(ref))
        out[rows] = np.where(signed, x[rows] - ref, ratio)
    return out


def predict_held_out(z: np.ndarray, y: Sequence, groups: Sequence, train: np.ndarray,
                     test: np.ndarray) -> np.ndarray:
    """Nearest-centroid predictions of the ``test`` rows (a mask), one classifier per
    group of rows (a key per row; one key for all: one classifier), each fitted on its
    group's ``train`` rows only."""
    y = np.asarray(y)
    keys = list(groups)
    pred = np.empty(y.size, dtype=y.dtype)
    for g in dict.fromkeys(keys):
        mine = np.array([k == g for k in keys])
        if (test & mine).any():
            clf = NearestCentroid.fit(z[train & mine], y[train & mine])
            pred[test & mine] = clf.predict(z[test & mine])
    return pred[test]
