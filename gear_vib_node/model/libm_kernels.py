"""The compiled loops of `model/libm.py`, one per function: the C library's scalar
function at each point. A module of their own so that importing the model's tabulating
code (the fault kinds, for their keys, on the reading side) loads no numba; libm imports
this at its first call."""

from __future__ import annotations

import math

from gear_vib_node.jit import kernel


@kernel
def sin(x, out):
    for i in range(x.size):
        out[i] = math.sin(x[i])


@kernel
def cos(x, out):
    for i in range(x.size):
        out[i] = math.cos(x[i])


@kernel
def tan(x, out):
    for i in range(x.size):
        out[i] = math.tan(x[i])


@kernel
def arccos(x, out):
    for i in range(x.size):
        out[i] = math.acos(x[i])


@kernel
def arctan2(y, x, out):
    for i in range(y.size):
        out[i] = math.atan2(y[i], x[i])


@kernel
def hypot(x, y, out):
    for i in range(x.size):
        out[i] = math.hypot(x[i], y[i])


@kernel
def power(x, p, out):
    for i in range(x.size):
        out[i] = x[i] ** p[i]
