"""The failure-probability surface P_G(u0, v0, alpha_w, condition) of one vehicle class.

A surface holds, on a grid over the 10-min mean wind speed ``u0`` (at the height
``metadata["reference_height"]`` over terrain of roughness ``metadata["roughness_length"]``),
the vehicle speed ``v0`` and the wind angle ``alpha_w`` (dissertation convention: 0 wind
perpendicular to travel, +pi/2 headwind), for each road condition or track case, the
conditional failure probability for one gust P_G (section 5.4) and an upper confidence bound.

Interpolation is multilinear in ``log P`` (P_G spans many decades and is close to log-linear
between grid nodes); probabilities are floored at ``PROBABILITY_FLOOR`` before the log, so a
reported value is never below the floor.  P_G never decreases with ``u0``: the constructor takes
the cumulative maximum along ``u0`` and records in the metadata where and by how much it raised
values (``monotone_enforced``).  Outside the grid the answer is on the conservative side:

- ``u0`` above the grid: ``metadata["above_range_probability"]`` (default 1.0) for both values;
- ``u0`` below the grid: the values at the smallest ``u0`` (P_G is non-decreasing in ``u0``);
- ``v0`` or ``alpha_w`` outside their axes: the maximum of the interpolant over that whole axis
  (the worst the grid knows, since P_G is not monotone in either);
- NaN in any coordinate gives NaN (the caller must treat it as invalid, not as safe).
"""

import bisect
import copy
import json
import math

import numpy as np

_NUMBERS = (float, int)          # plain scalars (numpy's float64 is a float): the scalar path
PROBABILITY_FLOOR = 1e-12       # below any P_G a warning scheme acts on; keeps log finite
ABOVE_RANGE_DEFAULT = 1.0
REQUIRED_METADATA = ("model", "model_version", "reference_height", "roughness_length")


def _axis(name, values):
    a = np.asarray(values, dtype=float)
    if a.ndim != 1 or a.size < 2:
        raise ValueError(f"{name} must be a 1-d axis with at least 2 values, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite, got {a.tolist()}")
    if not np.all(np.diff(a) > 0.0):
        raise ValueError(f"{name} must be strictly increasing, got {a.tolist()}")
    return a


def enforce_monotone(probability, probability_upper):
    """Cumulative maximum along ``u0`` (axis 0); upper bound kept >= the estimate.

    Returns
    -------
    probability, probability_upper : ndarray
    report : dict
        ``cells`` (number of raised values of the estimate), ``max_increase`` (the largest
        absolute raise), ``where`` (up to 20 ``[i_u, i_v, i_a, i_c]`` index tuples) and
        ``upper_cells`` for the bound.
    """
    p = np.maximum.accumulate(probability, axis=0)
    up = np.maximum.accumulate(np.maximum(probability_upper, p), axis=0)
    raised = p > probability
    where = np.argwhere(raised)
    report = {
        "cells": int(raised.sum()),
        "max_increase": float((p - probability).max()) if raised.any() else 0.0,
        "where": where[:20].tolist(),
        "upper_cells": int((up > probability_upper).sum()),
    }
    return p, up, report


class Surface:
    """P_G for one vehicle class on a (u0, v0, alpha_w, condition) grid.

    Parameters
    ----------
    vehicle_class : str
        Class name (``car``, ``truck``...).
    mean_speed, vehicle_speed, wind_angle : array_like
        Strictly increasing axes: ``u0`` (m/s), ``v0`` (m/s), ``alpha_w`` (rad).
    conditions : sequence of str
        Names of the road conditions or track cases, e.g. ``("dry", "wet")``.
    probability, probability_upper : array_like, shape (n_u, n_v, n_a, n_c)
        P_G and its upper confidence bound, in [0, 1], ``upper >= probability``.
    metadata : dict
        JSON-serialisable provenance; must hold ``model``, ``model_version``,
        ``reference_height`` and ``roughness_length`` (m, both > 0); may hold
        ``above_range_probability`` (default 1.0) and anything else (method, seed, samples...).

    Raises
    ------
    ValueError
        Naming the parameter and the problem.
    """

    def __init__(self, vehicle_class, mean_speed, vehicle_speed, wind_angle, conditions,
                 probability, probability_upper, metadata):
        if not isinstance(vehicle_class, str) or not vehicle_class:
            raise ValueError(f"vehicle_class must be a non-empty string, got {vehicle_class!r}")
        self.vehicle_class = vehicle_class
        self.mean_speed = _axis("mean_speed", mean_speed)
        self.vehicle_speed = _axis("vehicle_speed", vehicle_speed)
        self.wind_angle = _axis("wind_angle", wind_angle)
        if self.mean_speed[0] < 0.0 or self.vehicle_speed[0] < 0.0:
            raise ValueError("mean_speed and vehicle_speed must be >= 0")
        conditions = tuple(conditions)
        if not conditions or not all(isinstance(c, str) and c for c in conditions):
            raise ValueError(f"conditions must be non-empty names, got {conditions!r}")
        if len(set(conditions)) != len(conditions):
            raise ValueError(f"conditions must be unique, got {conditions!r}")
        self.conditions = conditions
        shape = (self.mean_speed.size, self.vehicle_speed.size, self.wind_angle.size,
                 len(conditions))
        p = np.array(probability, dtype=float)
        up = np.array(probability_upper, dtype=float)
        for name, arr in (("probability", p), ("probability_upper", up)):
            if arr.shape != shape:
                raise ValueError(f"{name} must have shape {shape} (u0, v0, alpha_w, condition),"
                                 f" got {arr.shape}")
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"{name} must be finite ({int((~np.isfinite(arr)).sum())} "
                                 "non-finite values)")
            if arr.min() < 0.0 or arr.max() > 1.0:
                raise ValueError(f"{name} must lie in [0, 1], got range "
                                 f"[{arr.min():.6g}, {arr.max():.6g}]")
        if np.any(up < p):
            raise ValueError(f"probability_upper must be >= probability "
                             f"({int((up < p).sum())} values are below)")
        self.metadata = self._check_metadata(metadata)
        p, up, report = enforce_monotone(p, up)
        if report["cells"] or report["upper_cells"]:
            previous = self.metadata.get("monotone_enforced")
            self.metadata["monotone_enforced"] = {"applied": True, **report,
                                                  "previous": previous}
        else:
            self.metadata.setdefault("monotone_enforced", {"applied": False, "cells": 0})
        top = float(up[-1].max())
        if self.above_range_probability < top:
            # the package's promise: conservative outside the grid; P_G grows with u0, so a
            # wind above the grid cannot be safer than the top of the grid
            raise ValueError(f"metadata['above_range_probability'] = "
                             f"{self.above_range_probability:g} is below the grid's largest "
                             f"upper bound at the highest u0 ({top:.6g}); above the grid the "
                             "surface must stay conservative")
        self._p = p
        self._up = up
        # log tables per condition, estimate and bound side by side: (n_c, n_u, n_v, n_a, 2)
        both = np.stack([p, up], axis=-1)
        self._log = np.ascontiguousarray(
            np.moveaxis(np.log(np.maximum(both, PROBABILITY_FLOOR)), 3, 0))
        p.setflags(write=False)
        up.setflags(write=False)
        # plain-Python copies for the scalar fast path of probability() (the live engine asks
        # a dozen single points per decision; numpy's per-call overhead dominated there)
        self._axes_list = tuple(x.tolist() for x in (self.mean_speed, self.vehicle_speed,
                                                     self.wind_angle))
        self._scans = {}   # step -> the speed scan of max_vehicle_speed and its v0 cells
        self._log_lists = self._log.tolist()   # the same, nested lists, for the scalar path

    @staticmethod
    def _check_metadata(metadata):
        if not isinstance(metadata, dict):
            raise ValueError(f"metadata must be a dict, got {type(metadata).__name__}")
        try:
            metadata = json.loads(json.dumps(metadata, allow_nan=False))
        except (TypeError, ValueError) as exc:
            raise ValueError(f"metadata must be JSON-serialisable: {exc}") from None
        for key in REQUIRED_METADATA:
            if key not in metadata:
                raise ValueError(f"metadata must contain {key!r} "
                                 f"(required: {', '.join(REQUIRED_METADATA)})")
        for key in ("reference_height", "roughness_length"):
            value = metadata[key]
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
                    math.isfinite(value) and value > 0.0):
                raise ValueError(f"metadata[{key!r}] must be a finite number > 0 (m), "
                                 f"got {value!r}")
        above = metadata.setdefault("above_range_probability", ABOVE_RANGE_DEFAULT)
        if isinstance(above, bool) or not isinstance(above, (int, float)) or not (
                0.0 <= above <= 1.0):
            raise ValueError(f"metadata['above_range_probability'] must be in [0, 1], "
                             f"got {above!r}")
        return metadata

    # -- data access -------------------------------------------------------------------------

    @property
    def probability_table(self):
        """P_G on the grid, shape (n_u, n_v, n_a, n_c), read-only (after monotone enforcing)."""
        return self._p

    @property
    def probability_upper_table(self):
        """The upper bound on the grid, read-only."""
        return self._up

    @property
    def above_range_probability(self):
        """P_G used above the largest ``u0``."""
        return float(self.metadata["above_range_probability"])

    def condition_index(self, condition):
        """Index of a condition name; ValueError naming it and the known ones."""
        try:
            return self.conditions.index(condition)
        except ValueError:
            raise ValueError(f"unknown condition {condition!r} for the {self.vehicle_class} "
                             f"surface; known: {', '.join(self.conditions)}") from None

    def copy_metadata(self):
        """A deep copy of the metadata."""
        return copy.deepcopy(self.metadata)

    # -- interpolation -----------------------------------------------------------------------

    def probability(self, u0, v0, alpha_w, condition):
        """P_G and its upper bound at ``(u0, v0, alpha_w)`` for one condition.

        Parameters
        ----------
        u0 : array_like
            Mean wind speed in m/s at ``metadata["reference_height"]``.
        v0 : array_like
            Vehicle speed in m/s.
        alpha_w : array_like
            Wind angle in rad.
        condition : str
            One of ``conditions``.

        Returns
        -------
        p, p_upper : float or ndarray
            Broadcast shape of the inputs (floats for scalar inputs).

        Notes
        -----
        Multilinear interpolation of ``log max(P, 1e-12)``; outside the grid see the module
        docstring.
        """
        ic = self.condition_index(condition)
        plain = isinstance(u0, _NUMBERS) and isinstance(v0, _NUMBERS) and \
            isinstance(alpha_w, _NUMBERS)
        if plain or (np.ndim(u0) == 0 and np.ndim(v0) == 0 and np.ndim(alpha_w) == 0):
            scalar = self._probability_scalar(ic, float(u0), float(v0), float(alpha_w))
            if scalar is not None:
                return scalar
        u0, v0, alpha_w = np.broadcast_arrays(*(np.asarray(x, dtype=float)
                                                for x in (u0, v0, alpha_w)))
        shape = u0.shape
        u, v, a = (x.ravel() for x in (u0, v0, alpha_w))
        if np.any(u < 0.0) or np.any(v < 0.0):
            raise ValueError("u0 and v0 must be >= 0 (m/s)")
        both = np.exp(self._interp(self._log[ic], u, v, a))
        p, up = both[:, 0], both[:, 1]
        above = u > self.mean_speed[-1]
        p = np.where(above, self.above_range_probability, p)
        up = np.where(above, np.maximum(self.above_range_probability, up), up)
        bad = np.isnan(u) | np.isnan(v) | np.isnan(a)
        p[bad] = np.nan
        up[bad] = np.nan
        if shape == ():
            return float(p[0]), float(up[0])
        return p.reshape(shape), up.reshape(shape)

    def _probability_scalar(self, ic, u, v, a):
        """One point inside the v0 and alpha_w range, in plain Python; None: use the arrays.

        The same multilinear interpolation of log P as :meth:`_interp` (equal to rounding).
        """
        if u < 0.0 or v < 0.0:
            raise ValueError("u0 and v0 must be >= 0 (m/s)")
        if math.isnan(u) or math.isnan(v) or math.isnan(a):
            return math.nan, math.nan
        axis_u, axis_v, axis_a = self._axes_list
        if not (axis_v[0] <= v <= axis_v[-1] and axis_a[0] <= a <= axis_a[-1]):
            return None  # worst over the axis: the array path handles it
        if u > axis_u[-1]:
            up = math.exp(self._interp(self._log[ic], np.array([u]), np.array([v]),
                                       np.array([a]))[0, 1])
            return self.above_range_probability, max(self.above_range_probability, up)
        (iu, tu), (iv, tv), (ia, ta) = (_locate_scalar(axis_u, u), _locate_scalar(axis_v, v),
                                        _locate_scalar(axis_a, a))
        table = self._log_lists[ic]
        p = up = 0.0
        for du, wu in ((0, 1.0 - tu), (1, tu)):
            plane = table[iu + du]
            for dv, wv in ((0, 1.0 - tv), (1, tv)):
                row = plane[iv + dv]
                for da, wa in ((0, 1.0 - ta), (1, ta)):
                    w = wu * wv * wa
                    corner = row[ia + da]
                    p += w * corner[0]
                    up += w * corner[1]
        return math.exp(p), math.exp(up)

    def _node_column(self, ic, v, a, pick):
        """P at every u0 node for one (v0, alpha_w) inside the grid, shape (n_u, 1); else None.

        The interpolant at the u0 nodes is bilinear in (v0, alpha_w): one small array step
        instead of the general path (used by :meth:`critical_wind_speed` for single queries).
        """
        if math.isnan(v) or math.isnan(a) or v < 0.0:
            return None
        _, axis_v, axis_a = self._axes_list
        if not (axis_v[0] <= v <= axis_v[-1] and axis_a[0] <= a <= axis_a[-1]):
            return None
        (iv, tv), (ia, ta) = _locate_scalar(axis_v, v), _locate_scalar(axis_a, a)
        t = self._log[ic, :, iv:iv + 2, ia:ia + 2, pick]
        col = ((1.0 - tv) * (1.0 - ta) * t[:, 0, 0] + (1.0 - tv) * ta * t[:, 0, 1]
               + tv * (1.0 - ta) * t[:, 1, 0] + tv * ta * t[:, 1, 1])
        return np.exp(col)[:, None]

    def _interp(self, table, u, v, a):
        """Trilinear interpolation of ``table`` (n_u, n_v, n_a, k); worst-over-axis outside."""
        iu, tu = _locate(self.mean_speed, u)
        iv, tv = _locate(self.vehicle_speed, v)
        ia, ta = _locate(self.wind_angle, a)
        out = _trilinear(table, iu, tu, iv, tv, ia, ta)
        v_out = (v < self.vehicle_speed[0]) | (v > self.vehicle_speed[-1])
        a_out = (a < self.wind_angle[0]) | (a > self.wind_angle[-1])
        rows = np.nonzero(v_out | a_out)[0]
        if rows.size:
            worst = np.full((rows.size, table.shape[-1]), -np.inf)
            for j, fj in _nodes(self.vehicle_speed.size):
                for k, fk in _nodes(self.wind_angle.size):
                    jv = np.where(v_out[rows], j, iv[rows])
                    tjv = np.where(v_out[rows], fj, tv[rows])
                    ka = np.where(a_out[rows], k, ia[rows])
                    tka = np.where(a_out[rows], fk, ta[rows])
                    val = _trilinear(table, iu[rows], tu[rows], jv, tjv, ka, tka)
                    worst = np.maximum(worst, val)
            out[rows] = worst
        return out

    # -- inverse queries (section 7.4.2) ------------------------------------------------------

    def critical_wind_speed(self, p, v0, alpha_w, condition, upper=False):
        """Smallest ``u0`` (m/s) at which P_G (or its upper bound) reaches ``p``.

        The interpolant is non-decreasing and piecewise log-linear along ``u0``, so the root is
        found exactly: the first grid node at or above ``p``, then the log-linear segment before
        it.  Below the grid the value at the smallest ``u0`` holds, so if that already reaches
        ``p`` the answer is 0.0.  If the grid never reaches ``p``, the answer is the largest
        ``u0`` when ``above_range_probability >= p`` (conservative), else NaN.

        Parameters
        ----------
        p : float
            Probability level in (0, 1].
        v0, alpha_w : array_like
            Vehicle speed (m/s), wind angle (rad); broadcast together.
        condition : str
        upper : bool
            Use the upper confidence bound instead of the estimate (the cautious choice).

        Returns
        -------
        float or ndarray
        """
        p = float(p)
        if not 0.0 < p <= 1.0:
            raise ValueError(f"p must be in (0, 1], got {p!r}")
        pick = 1 if upper else 0
        if np.ndim(v0) == 0 and np.ndim(alpha_w) == 0:
            column = self._node_column(self.condition_index(condition), float(v0),
                                       float(alpha_w), pick)
            if column is not None:  # the common single query, without array overhead
                return self._first_crossing(column[:, 0].tolist(), p)
        v0, alpha_w = np.broadcast_arrays(np.asarray(v0, dtype=float),
                                          np.asarray(alpha_w, dtype=float))
        shape = v0.shape
        v, a = v0.ravel(), alpha_w.ravel()
        n_u = self.mean_speed.size
        uu = np.repeat(self.mean_speed, v.size)
        column = self.probability(uu, np.tile(v, n_u), np.tile(a, n_u), condition)[pick]
        column = column.reshape(n_u, v.size)
        out = np.array([self._first_crossing(column[:, i].tolist(), p) for i in range(v.size)])
        return float(out[0]) if shape == () else out.reshape(shape)

    def _first_crossing(self, col, p):
        """Smallest u0 at which the node values ``col`` reach ``p``.

        ``col`` is non-decreasing and log-linear between nodes; see
        :meth:`critical_wind_speed`.
        """
        if any(math.isnan(x) for x in col):
            return math.nan
        for j, value in enumerate(col):
            if value >= p:
                break
        else:
            return float(self._axes_list[0][-1]) if self.above_range_probability >= p \
                else math.nan
        if j == 0:
            return 0.0
        axis = self._axes_list[0]
        l0 = math.log(max(col[j - 1], PROBABILITY_FLOOR))
        l1 = math.log(max(col[j], PROBABILITY_FLOOR))
        logp = math.log(max(p, PROBABILITY_FLOOR))
        t = (logp - l0) / (l1 - l0) if l1 > l0 else 1.0
        t = min(max(t, 0.0), 1.0)
        return axis[j - 1] + t * (axis[j] - axis[j - 1])

    def max_vehicle_speed(self, p, u0, alpha_w, condition, upper=False, step=0.25):
        """Largest ``v0`` (m/s) such that P_G <= ``p`` at every speed from the slowest up to it.

        P_G is not always monotone in ``v0`` (the yaw angle falls while the relative wind
        rises), so a speed limit must be safe for every speed below it: the interpolant is
        scanned from the smallest ``v0`` of the grid in steps of ``step`` m/s (plus the grid
        nodes) and the scan stops at the first speed where P_G > p.  NaN if even the slowest
        speed exceeds ``p``; at most the largest ``v0`` of the grid.

        Parameters
        ----------
        p : float
            Probability level in (0, 1].
        u0, alpha_w : float
            Mean wind speed (m/s), wind angle (rad).
        condition : str
        upper : bool
            Use the upper confidence bound.
        step : float
            Scan step in m/s.

        Returns
        -------
        float
        """
        p = float(p)
        if not 0.0 < p <= 1.0:
            raise ValueError(f"p must be in (0, 1], got {p!r}")
        if not (np.isfinite(step) and step > 0.0):
            raise ValueError(f"step must be finite and > 0, got {step!r}")
        if not (np.isfinite(u0) and np.isfinite(alpha_w)):
            return float("nan")
        hi = self.vehicle_speed[-1]
        pick = 1 if upper else 0
        scan, iv, tv = self._speed_scan(float(step))
        u0, alpha_w = float(u0), float(alpha_w)
        axis_u, _, axis_a = self._axes_list
        if 0.0 <= u0 <= axis_u[-1] and axis_a[0] <= alpha_w <= axis_a[-1]:
            # inside the grid the interpolant at the v0 nodes is bilinear in (u0, alpha_w) and
            # linear in v0 between them: one node column, then the scan (the live engine asks
            # this on every RESTRICTED assessment; the general path cost ~25x more)
            (iu, tu), (ia, ta) = _locate_scalar(axis_u, u0), _locate_scalar(axis_a, alpha_w)
            t = self._log[self.condition_index(condition), iu:iu + 2, :, ia:ia + 2, pick]
            nodes = ((1.0 - tu) * ((1.0 - ta) * t[0, :, 0] + ta * t[0, :, 1])
                     + tu * ((1.0 - ta) * t[1, :, 0] + ta * t[1, :, 1]))
            values = np.exp((1.0 - tv) * nodes[iv] + tv * nodes[iv + 1])
        else:
            values = self.probability(np.full(scan.size, u0), scan, np.full(scan.size, alpha_w),
                                      condition)[pick]
        above = np.nonzero(values > p)[0]
        if above.size == 0:
            return float(hi)
        if above[0] == 0:
            return float("nan")
        return float(scan[above[0] - 1])

    def _speed_scan(self, step):
        """The speeds :meth:`max_vehicle_speed` scans at ``step`` and their v0 cells, cached."""
        cached = self._scans.get(step)
        if cached is None:
            if len(self._scans) >= 8:   # callers use one or two steps; bound the memory
                self._scans.clear()
            lo, hi = self.vehicle_speed[0], self.vehicle_speed[-1]
            scan = np.union1d(np.arange(lo, hi, step), self.vehicle_speed)
            cached = self._scans[step] = (scan, *_locate(self.vehicle_speed, scan))
        return cached

    def __repr__(self):
        return (f"Surface({self.vehicle_class!r}, u0 {self.mean_speed[0]:g}..."
                f"{self.mean_speed[-1]:g} m/s x{self.mean_speed.size}, "
                f"v0 x{self.vehicle_speed.size}, alpha_w x{self.wind_angle.size}, "
                f"conditions={self.conditions})")


def _locate(axis, x):
    """Cell index and fraction, clamped to the axis (outside handled by the caller)."""
    i = np.clip(np.searchsorted(axis, x, side="right") - 1, 0, axis.size - 2)
    with np.errstate(invalid="ignore"):
        t = np.clip((x - axis[i]) / (axis[i + 1] - axis[i]), 0.0, 1.0)
    t = np.where(np.isnan(t), 0.0, t)
    return i, t


def _locate_scalar(axis, x):
    """:func:`_locate` for one value on a plain list."""
    i = min(max(bisect.bisect_right(axis, x) - 1, 0), len(axis) - 2)
    t = (x - axis[i]) / (axis[i + 1] - axis[i])
    return i, min(max(t, 0.0), 1.0)


def _nodes(n):
    """Node j of an axis of n nodes as (cell, fraction): cell min(j, n - 2), fraction 0 or 1."""
    return [(min(j, n - 2), float(j == n - 1)) for j in range(n)]


def _trilinear(table, iu, tu, iv, tv, ia, ta):
    tu, tv, ta = tu[:, None], tv[:, None], ta[:, None]
    out = 0.0
    for du, wu in ((0, 1.0 - tu), (1, tu)):
        for dv, wv in ((0, 1.0 - tv), (1, tv)):
            for da, wa in ((0, 1.0 - ta), (1, ta)):
                out = out + wu * wv * wa * table[iu + du, iv + dv, ia + da]
    return out
