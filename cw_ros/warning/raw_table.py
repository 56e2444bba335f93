"""The risk policy's raw levels of a whole record at once, for the skipping monitor.

:class:`cw_ros.warning.skipping.SkippingMonitor` needs, at every new statistics snapshot, the
raw level of every class at the anemometer (``RiskPolicy.raw``: ``u0`` by the log law and the
turbulence adjustment, ``P_G`` at each carriageway's angle, thresholds, the ``v0`` scan of
``Surface.max_vehicle_speed`` for RESTRICTED against CLOSED).  One snapshot at a time that is a
Python call chain per class; over the arrays of a recorded record it is a few NumPy steps.

:func:`risk_raw_table` computes the levels for every snapshot of a record (the values the
warning node receives: float32-rounded mean, turbulence intensity and direction), with a
``certain`` flag per entry.  An entry is certain only where rounding cannot change it:

- ``u0`` inside the grid's ``u0`` range and every angle inside its ``alpha_w`` range, the
  class's reference speed inside the ``v0`` range (outside, the surface switches to its
  above-range value or worst-over-axis rules: the exact path decides);
- ``log P_G`` of the worst angle farther than ``MARGIN`` from both thresholds;
- for a level at or above ``restricted``: every scan point up to the first exceedance farther
  than ``MARGIN`` from ``log restricted``; where the two angles of a two-way site are within
  ``MARGIN`` of each other (and not equal), which one is "worst" picks the scan's angle, so
  the scans at both angles must meet that and stop at the same point (a saturated surface,
  P_G = 1 at both angles, is the common case).

``MARGIN`` (1e-9 in ``log P``) covers the differences between this array evaluation and the
policy's scalar one: the interpolation's rounding (~1e-13), numpy's vector ``sin``/``cos``/
``arctan2`` against the scalar calls (an ulp of the angle, times the table's largest slope) and
the ``u0`` formula's rounding (``_LevelBound.U0_ROUNDING``, times the largest slope), all
added to the margin explicitly.  An uncertain entry is left to the policy's own ``raw``.

Assumes the surface's multilinear interpolation of ``log P`` (``Surface._interp``) and the
policy's ``_to_surface_speed`` formula; a policy subclass with another conversion gets no
table (:func:`risk_raw_table` returns None).
"""

import math

import numpy as np

from cw_ros.messages import ADVISORY, CLOSED, NONE, RESTRICTED
from cw_ros.warning.policies import PEAK_FACTOR, RiskPolicy, fold_angle
from cw_ros.wind.profile import turbulence_intensity
from cw_ros.wind.statistics import wind_angle

MARGIN = 1e-9          # log space, as cw_ros.warning.skipping._LevelBound.MARGIN
U0_ROUNDING = 1e-12    # relative, as _LevelBound.U0_ROUNDING
ANGLE_ROUNDING = 1e-12  # rad: numpy's vector trigonometry against its scalar calls (~1e-16)
SCAN_STEP = 0.25       # m/s, the step RiskPolicy.raw passes to max_vehicle_speed (its default)


class RawTable:
    """Per class: ``level`` (int8), ``speed_limit`` (m/s), ``severity`` and ``certain``, per row."""

    def __init__(self, levels, limits, severities, certain):
        self.levels, self.limits = levels, limits
        self.severities, self.certain = severities, certain

    def entry(self, name, i):
        """``(level, speed_limit, severity)`` of class ``name`` at row ``i``; None: uncertain."""
        if not self.certain[name][i]:
            return None
        return (int(self.levels[name][i]), float(self.limits[name][i]),
                float(self.severities[name][i]))


def risk_raw_table(policy, site, surfaces, condition, anemometer, mean, ti, direction,
                   rows=None):
    """The raw levels of every class at every row of one anemometer's snapshots, or None.

    Parameters
    ----------
    policy : RiskPolicy
        The engine's policy (None is returned for any other policy or subclass conversion).
    site : Site
    surfaces : dict
        Class -> Surface (the engine's).
    condition : str
        Road condition in force (the table is valid for it only).
    anemometer : Anemometer
    mean, ti, direction : ndarray
        The snapshots' ``mean_speed``, ``turbulence_intensity`` and ``mean_direction`` as
        received (float32 values).
    rows : ndarray of int, optional
        Compute only these rows (the others are uncertain); default all.

    Returns
    -------
    RawTable or None
        Classes without a surface, or whose surface lacks ``condition``, are absent (their raw
        is fail-safe: the exact path gives it).
    """
    if not isinstance(policy, RiskPolicy) or type(policy).raw is not RiskPolicy.raw or \
            type(policy)._to_surface_speed is not RiskPolicy._to_surface_speed:
        return None
    mean, ti, direction = (np.asarray(x, dtype=float) for x in (mean, ti, direction))
    full = mean.size
    if rows is not None:
        rows = np.asarray(rows, dtype=np.int64)
        mean, ti, direction = mean[rows], ti[rows], direction[rows]
    alpha = wind_angle(direction, site.bearing)
    first = fold_angle(alpha)
    angles = [first]
    if site.two_way:
        second = fold_angle(-first)
        # the policy passes one angle where both are equal: the max is the same either way
        angles.append(np.where(second != first, second, first))
    th = site.thresholds
    log_adv, log_res = math.log(th.advisory), math.log(th.restricted)
    col = int(site.use_upper_bound)
    levels, limits, severities, certain = {}, {}, {}, {}
    for c in site.classes:
        surface = surfaces.get(c.name)
        if surface is None or condition not in surface.conditions:
            continue
        ic = surface.condition_index(condition)
        axis_u, axis_v, axis_a = (np.asarray(x, dtype=float) for x in surface._axes_list)
        v_ref = float(c.reference_speed)
        table = surface._log[ic]
        log_t = table[..., col]
        slope_u = float(np.max(np.abs(np.diff(log_t, axis=0)) / np.diff(axis_u)[:, None, None]))
        slope_a = float(np.max(np.abs(np.diff(log_t, axis=2)) / np.diff(axis_a)[None, None, :]))
        if not (math.isfinite(slope_u) and math.isfinite(slope_a)
                and axis_v[0] <= v_ref <= axis_v[-1]):
            continue
        u0 = _surface_speed(site, surface, anemometer, mean, ti)
        n = u0.size
        margin = MARGIN + slope_u * U0_ROUNDING * 2.0 * np.abs(u0) + slope_a * ANGLE_ROUNDING
        top = axis_u[-1]
        with np.errstate(invalid="ignore"):
            inside = np.isfinite(u0) & (u0 >= 0.0) & (u0 * (1.0 + U0_ROUNDING) <= top)
            # above the grid the surface answers its above-range value (module docstring)
            beyond = np.isfinite(u0) & (u0 * (1.0 - U0_ROUNDING) > top)
        for a in angles:
            ok_a = np.isfinite(a) & (a >= axis_a[0]) & (a <= axis_a[-1])
            inside &= ok_a
            beyond &= ok_a
        known = inside | beyond
        u_in = np.where(known, np.minimum(u0, top), axis_u[0])
        a_in = [np.where(known, a, axis_a[0]) for a in angles]
        plane = _plane(surface, table, col, v_ref)
        logs = [_bilinear(surface, plane, u_in, a) for a in a_in]
        lp, worst_angle = logs[0], a_in[0]
        ok = known & (np.abs(lp - log_adv) > margin) & (np.abs(lp - log_res) > margin)
        tie = np.zeros(n, dtype=bool)
        if len(logs) == 2:
            # np.argmax semantics of the policy: the second angle only when strictly worse;
            # the worst angle is the speed-limit scan's, so near ties matter at RESTRICTED up
            take = logs[1] > logs[0]
            tie = (np.abs(logs[1] - logs[0]) <= margin) & (angles[1] != angles[0])
            lp = np.where(take, logs[1], logs[0])
            worst_angle = np.where(take, a_in[1], a_in[0])
            ok = known & (np.abs(lp - log_adv) > margin) & (np.abs(lp - log_res) > margin)
        # above the grid P_G is the above-range value at every v0 (the upper bound no less):
        # CLOSED when that exceeds the safety level, whatever the angle; otherwise the exact
        # path decides (a surface whose above-range value is below the safety level)
        log_above = math.log(surface.above_range_probability)
        closed_above = log_above > log_res + MARGIN
        ok = np.where(beyond, closed_above, ok)
        lp = np.where(beyond, log_above if col == 0 else np.maximum(log_above, lp), lp)
        level = np.where(lp < log_adv, NONE, ADVISORY).astype(np.int8)
        level[beyond] = CLOSED
        limit = np.full(n, math.nan)
        high = np.flatnonzero(ok & (lp > log_res) & ~beyond)
        if high.size:
            k, dist, scan = _first_exceedance(surface, table, col, u_in[high],
                                              worst_angle[high], log_res)
            ok[high] &= dist > margin[high]
            # a near tie of the two angles (both at P_G = 1 on a saturated surface, say): the
            # policy may scan either angle, so the entry is certain only where both scans give
            # the same first exceedance, each clear of its margin
            tied = np.flatnonzero(tie[high])
            if tied.size:
                rows_t = high[tied]
                other = np.where(worst_angle[rows_t] == a_in[0][rows_t], a_in[1][rows_t],
                                 a_in[0][rows_t])
                k2, dist2, _ = _first_exceedance(surface, table, col, u_in[rows_t], other,
                                                 log_res)
                ok[rows_t] &= (k2 == k[tied]) & (dist2 > margin[rows_t])
            v_max = np.where(k == 0, math.nan, scan[np.maximum(k - 1, 0)])
            restricted = np.isfinite(v_max) & (v_max >= th.min_speed)
            level[high] = np.where(restricted, RESTRICTED, CLOSED)
            limit[high] = np.where(restricted, np.minimum(v_max, v_ref), math.nan)
        severity = np.exp(lp)
        if rows is not None:
            level, limit, severity, ok = (_scatter(x, rows, full, fill) for x, fill in (
                (level, NONE), (limit, math.nan), (severity, math.nan), (ok, False)))
        levels[c.name], limits[c.name], certain[c.name] = level, limit, ok
        severities[c.name] = severity
    return RawTable(levels, limits, severities, certain)


def _scatter(values, rows, size, fill):
    out = np.full(size, fill, dtype=values.dtype)
    out[rows] = values
    return out


def _plane(surface, table, col, v0):
    """The log table at vehicle speed ``v0`` (inside the axis): linear between its nodes."""
    axis_v = surface.vehicle_speed
    iv = int(np.clip(np.searchsorted(axis_v, v0, side="right") - 1, 0, axis_v.size - 2))
    tv = min(max((v0 - axis_v[iv]) / (axis_v[iv + 1] - axis_v[iv]), 0.0), 1.0)
    return (1.0 - tv) * table[:, iv, :, col] + tv * table[:, iv + 1, :, col]


def _bilinear(surface, plane, u0, alpha):
    """``log P`` at ``(u0, alpha)`` on a plane of :func:`_plane`.

    The surface's multilinear interpolant factored (equal to ``Surface._interp`` to rounding),
    clamped to the axes as it clamps.
    """
    axis_u, axis_a = surface.mean_speed, surface.wind_angle
    iu = np.clip(np.searchsorted(axis_u, u0, side="right") - 1, 0, axis_u.size - 2)
    tu = np.clip((u0 - axis_u[iu]) / (axis_u[iu + 1] - axis_u[iu]), 0.0, 1.0)
    ia = np.clip(np.searchsorted(axis_a, alpha, side="right") - 1, 0, axis_a.size - 2)
    ta = np.clip((alpha - axis_a[ia]) / (axis_a[ia + 1] - axis_a[ia]), 0.0, 1.0)
    return ((1.0 - tu) * (1.0 - ta) * plane[iu, ia] + (1.0 - tu) * ta * plane[iu, ia + 1]
            + tu * (1.0 - ta) * plane[iu + 1, ia] + tu * ta * plane[iu + 1, ia + 1])


def _first_exceedance(surface, table, col, u0, alpha, log_res):
    """The first ``v0`` scan point above ``log_res`` per row, and how clear the scan is of it.

    Returns ``(k, distance, scan)``: the index of that point (the scan's length if none), the
    smallest distance to ``log_res`` of every point up to it, and the scan.
    """
    excess, scan = _scan_excess(surface, table, col, u0, alpha)
    excess -= log_res
    above = excess > 0.0
    k = np.where(above.any(axis=1), np.argmax(above, axis=1), scan.size)
    # every scan point up to and including the first exceedance decides the answer
    upto = np.arange(scan.size)[None, :] <= k[:, None]
    return k, np.where(upto, np.abs(excess), np.inf).min(axis=1), scan


def _scan_excess(surface, table, col, u0, alpha):
    """``log P`` over the ``v0`` scan of ``Surface.max_vehicle_speed`` at each ``(u0, alpha)``.

    The surface's multilinear interpolant factored: bilinear in ``u0`` and ``alpha_w`` at the
    ``v0`` nodes, then linear in ``v0`` (equal to ``Surface._interp`` to rounding, ~1e-13, as
    in ``cw_ros.warning.skipping._SpeedLimitBound``).  Returns ``(values (n, k), scan)``.
    """
    axis_u, axis_v, axis_a = surface.mean_speed, surface.vehicle_speed, surface.wind_angle
    scan = np.union1d(np.arange(axis_v[0], axis_v[-1], SCAN_STEP), axis_v)
    iv = np.clip(np.searchsorted(axis_v, scan, side="right") - 1, 0, axis_v.size - 2)
    tv = np.clip((scan - axis_v[iv]) / (axis_v[iv + 1] - axis_v[iv]), 0.0, 1.0)
    iu = np.clip(np.searchsorted(axis_u, u0, side="right") - 1, 0, axis_u.size - 2)
    tu = np.clip((u0 - axis_u[iu]) / (axis_u[iu + 1] - axis_u[iu]), 0.0, 1.0)[:, None]
    ia = np.clip(np.searchsorted(axis_a, alpha, side="right") - 1, 0, axis_a.size - 2)
    ta = np.clip((alpha - axis_a[ia]) / (axis_a[ia + 1] - axis_a[ia]), 0.0, 1.0)[:, None]
    t = table[..., col]
    node = ((1.0 - tu) * (1.0 - ta) * t[iu, :, ia] + (1.0 - tu) * ta * t[iu, :, ia + 1]
            + tu * (1.0 - ta) * t[iu + 1, :, ia] + tu * ta * t[iu + 1, :, ia + 1])
    return (1.0 - tv) * node[:, iv] + tv * node[:, iv + 1], scan


def _surface_speed(site, surface, anem, mean, ti):
    """``RiskPolicy._to_surface_speed`` over arrays (the log law, eq. 2.4, and eq. 2.76)."""
    z_ref = float(surface.metadata["reference_height"])
    z0_surface = float(surface.metadata["roughness_length"])
    z0 = anem.roughness_length
    u_ref = mean * (math.log(z_ref / z0) / math.log(anem.height / z0)) * site.shelter_factor
    i_site = turbulence_intensity(z_ref, z0)
    scale = math.log(anem.height / z0) / math.log(z_ref / z0)
    with np.errstate(invalid="ignore"):
        measured = np.isfinite(ti) & (ti > 0)
    i_site = np.where(measured, np.maximum(i_site, np.where(measured, ti, 0.0) * scale), i_site)
    factor = np.maximum(1.0, (1.0 + PEAK_FACTOR * i_site)
                        / (1.0 + PEAK_FACTOR * turbulence_intensity(z_ref, z0_surface)))
    return u_ref * factor
