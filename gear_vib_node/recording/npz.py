"""Reading the .npz files of ``gear-vib simulate`` (and of a dataset's npz members), with
a clear error for every way such a file can be broken: missing, empty, truncated, not a
zip archive, holding objects, without an array a reader needs, arrays of unequal length,
or parameters that do not parse."""

from __future__ import annotations

import json
import zipfile
import zlib
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from gear_vib_node.errors import UserError


class NpzError(UserError, ValueError):
    """An .npz that cannot be read as an output of gear_vib_node; names the file."""


def read_npz(path: str | Path) -> dict[str, np.ndarray]:
    """Every array of the file, loaded (numeric or text; no pickled objects)."""
    path = Path(path)
    if not path.is_file():
        raise NpzError(f"{path}: no such file")
    if path.stat().st_size == 0:
        raise NpzError(f"{path}: is empty (0 bytes); allowed an .npz of gear-vib simulate")
    if not zipfile.is_zipfile(path):
        raise NpzError(f"{path}: is not an .npz archive (truncated, or another kind of file)")
    try:
        with np.load(path, allow_pickle=False) as z:
            if not isinstance(z, np.lib.npyio.NpzFile):
                raise NpzError(f"{path}: is one .npy array, not an .npz archive")
            arrays = {k: z[k] for k in z.files}
    except NpzError:
        raise
    except ValueError as exc:
        why = ("holds Python objects, which are not loaded" if "pickle" in str(exc)
               else f"is not an .npz archive ({exc})")
        raise NpzError(f"{path}: {why}") from exc
    except (zipfile.BadZipFile, EOFError, OSError, zlib.error, KeyError) as exc:
        raise NpzError(f"{path}: is truncated or not an .npz archive ({exc})") from exc
    if not arrays:
        raise NpzError(f"{path}: holds no arrays")
    return arrays


def require(arrays: dict[str, np.ndarray], names: Iterable[str], path: str | Path,
            what: str = "gear-vib simulate") -> None:
    """The arrays ``names`` are there, or an error naming the first that is not."""
    missing = [n for n in names if n not in arrays]
    if missing:
        raise NpzError(f"{path}: has no {', '.join(missing)} array; allowed an .npz of "
                       f"{what}")


def same_length(arrays: dict[str, np.ndarray], names: Iterable[str], path: str | Path
                ) -> int:
    """The common length of the 1-D arrays ``names``, or an error naming a mismatch."""
    names = list(names)
    lengths = {n: arrays[n].shape[0] if arrays[n].ndim == 1 else -1 for n in names}
    first = names[0]
    for n, size in lengths.items():
        if size != lengths[first]:
            raise NpzError(f"{path}: {n} has {size} samples and {first} "
                           f"{lengths[first]}; allowed 1-D arrays of one length")
    return lengths[first]


def params_of(arrays: dict[str, np.ndarray], path: str | Path) -> dict[str, Any]:
    """The resolved parameters stored in the file (params_json), as a dict."""
    require(arrays, ["params_json"], path)
    try:
        values = json.loads(str(arrays["params_json"]))
    except (json.JSONDecodeError, UnicodeError) as exc:
        raise NpzError(f"{path}: params_json does not parse ({exc})") from exc
    if not isinstance(values, dict):
        raise NpzError(f"{path}: params_json is not a mapping of parameters")
    return values
