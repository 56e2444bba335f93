"""Surface files: one ``.npz`` per vehicle class, JSON metadata, no pickle, atomic writes.

Format version 1, the arrays of a ``numpy.savez_compressed`` archive:

=====================  =====================  ===============================================
key                    dtype / shape          meaning
=====================  =====================  ===============================================
``format_version``     int64, ()              1
``vehicle_class``      unicode, ()            class name
``mean_speed``         float64, (n_u,)        u0 in m/s, strictly increasing
``vehicle_speed``      float64, (n_v,)        v0 in m/s, strictly increasing
``wind_angle``         float64, (n_a,)        alpha_w in rad, strictly increasing
``conditions``         unicode, (n_c,)        road condition / track case names
``probability``        float32/64, (n_u, n_v, n_a, n_c)   P_G in [0, 1]
``probability_upper``  float32/64, same       upper confidence bound, >= P_G
``metadata``           unicode, ()            JSON object (provenance, see ``Surface``)
=====================  =====================  ===============================================

Every array is read with ``allow_pickle=False`` (an object array is refused by numpy itself).
Probabilities may be stored as float32 to keep the shipped files small: rounding is monotone,
so the order of estimate and bound and the monotonicity along u0 survive it.
"""

import json
import os

import numpy as np

from cw_ros.files import write_atomic
from cw_ros.surfaces.surface import Surface

FORMAT_VERSION = 1
KEYS = ("format_version", "vehicle_class", "mean_speed", "vehicle_speed", "wind_angle",
        "conditions", "probability", "probability_upper", "metadata")


class SurfaceError(ValueError):
    """A surface file is missing, unreadable, corrupt or invalid; the message names the file."""


def save_surface(surface, path, probability_dtype=np.float64):
    """Write ``surface`` to ``path`` atomically (temporary file in the same folder, then rename).

    Parameters
    ----------
    surface : Surface
    path : str or os.PathLike
        Target ``.npz`` file; its folder must exist.
    probability_dtype : numpy dtype
        ``float64`` (default) or ``float32`` for the probability tables.
    """
    path = os.fspath(path)
    dtype = np.dtype(probability_dtype)
    if dtype not in (np.dtype(np.float32), np.dtype(np.float64)):
        raise ValueError(f"probability_dtype must be float32 or float64, got {dtype}")
    p = surface.probability_table.astype(dtype)
    up = np.maximum(surface.probability_upper_table.astype(dtype), p)
    arrays = {
        "format_version": np.asarray(FORMAT_VERSION, dtype=np.int64),
        "vehicle_class": np.asarray(surface.vehicle_class),
        "mean_speed": surface.mean_speed,
        "vehicle_speed": surface.vehicle_speed,
        "wind_angle": surface.wind_angle,
        "conditions": np.asarray(surface.conditions),
        "probability": p,
        "probability_upper": up,
        "metadata": np.asarray(json.dumps(surface.metadata, allow_nan=False, sort_keys=True)),
    }
    write_atomic(path, lambda fh: np.savez_compressed(fh, **arrays))


def load_surface(path):
    """Read and validate a surface file.

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    Surface

    Raises
    ------
    SurfaceError
        For a missing, truncated, corrupt or invalid file, an unknown format version, missing
        or unknown keys, or data the ``Surface`` constructor refuses; the message starts with
        the file name.
    """
    path = os.fspath(path)
    try:
        data = np.load(path, allow_pickle=False)
        if not isinstance(data, np.lib.npyio.NpzFile):
            raise SurfaceError(f"{path}: not an .npz archive (a bare .npy array)")
        with data:
            present = set(data.files)
            missing = [k for k in KEYS if k not in present]
            if missing:
                raise SurfaceError(f"{path}: missing key(s) {', '.join(missing)}")
            unknown = sorted(present - set(KEYS))
            if unknown:
                raise SurfaceError(f"{path}: unknown key(s) {', '.join(unknown)} "
                                   f"for format version {FORMAT_VERSION}")
            arrays = {k: data[k] for k in KEYS}
    except SurfaceError:
        raise
    except FileNotFoundError:
        raise SurfaceError(f"{path}: no such file") from None
    except Exception as exc:   # zipfile and numpy raise a zoo of types on corrupt input
        # (BadZipFile, zlib.error, EOFError, NotImplementedError, RuntimeError, TokenError,
        # MemoryError for absurd headers...): all mean the file is corrupt, none may escape raw
        raise SurfaceError(f"{path}: unreadable or corrupt surface file "
                           f"({type(exc).__name__}: {exc})") from None
    try:
        return _from_arrays(arrays)
    except SurfaceError as exc:
        raise SurfaceError(f"{path}: {exc}") from None
    except ValueError as exc:
        raise SurfaceError(f"{path}: invalid surface: {exc}") from None


def _scalar_text(arrays, key):
    a = arrays[key]
    if a.shape != () or a.dtype.kind != "U":
        raise SurfaceError(f"{key} must be a unicode scalar, got dtype {a.dtype} shape {a.shape}")
    return str(a[()])


def _from_arrays(arrays):
    version = arrays["format_version"]
    if version.shape != () or version.dtype.kind not in "iu":
        raise SurfaceError(f"format_version must be an integer scalar, got {version!r}")
    if int(version) != FORMAT_VERSION:
        raise SurfaceError(f"unknown format_version {int(version)} "
                           f"(this reader knows {FORMAT_VERSION})")
    vehicle_class = _scalar_text(arrays, "vehicle_class")
    conditions = arrays["conditions"]
    if conditions.ndim != 1 or conditions.dtype.kind != "U":
        raise SurfaceError(f"conditions must be a 1-d unicode array, got dtype "
                           f"{conditions.dtype} shape {conditions.shape}")
    for key in ("mean_speed", "vehicle_speed", "wind_angle", "probability", "probability_upper"):
        if arrays[key].dtype.kind != "f":
            raise SurfaceError(f"{key} must be floating point, got dtype {arrays[key].dtype}")
    try:
        metadata = json.loads(_scalar_text(arrays, "metadata"))
    except json.JSONDecodeError as exc:
        raise SurfaceError(f"metadata is not valid JSON: {exc}") from None
    if not isinstance(metadata, dict):
        raise SurfaceError("metadata must be a JSON object")
    return Surface(vehicle_class, arrays["mean_speed"], arrays["vehicle_speed"],
                   arrays["wind_angle"], [str(c) for c in conditions], arrays["probability"],
                   arrays["probability_upper"], metadata)
