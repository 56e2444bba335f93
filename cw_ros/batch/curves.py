"""Probabilistic characteristic curves: P_G against u0 (figures 7.9-7.19), as PNG.

A line per vehicle class at one vehicle speed (figures 7.9, 7.10, 7.12, 7.15), or a line per
vehicle speed for one class (figures 7.8, 7.11), on a log P_G axis, with the policy's threshold
lines: for ``risk`` the two probability levels of section 7.4.2 (5e-3 conservative, 2e-2 safety
level; the site file's defaults) as horizontal lines; for a published threshold scheme its
winds for the plotted condition as vertical lines (mean-wind schemes as published; gust schemes
converted to the equivalent 10-min mean, an estimate: ``cw_ros.batch.critical``).

The points are the surface's own ``u0`` nodes: the surface interpolates ``log P_G`` linearly
between them, which is a straight segment on this log axis, so the drawn line *is* the
interpolant.  Values at the probability floor (1e-12) are left out (not drawn).
"""

import math
import os

import numpy as np

from cw_ros.batch.critical import scheme_actions
from cw_ros.files import write_atomic
from cw_ros.surfaces.surface import PROBABILITY_FLOOR
from cw_ros.warning.policies import POLICY_NAMES, SCHEMES

# Section 7.4.2 (lines 2781-2789): safety level 2e-2, conservative safety level 5e-3; the same
# values are the site file's defaults (thresholds.advisory / thresholds.restricted).
RISK_LEVELS = (("advisory (conservative level)", 5e-3), ("restricted (safety level)", 2e-2))
DEFAULT_SPEEDS_KMH = (30.0, 60.0, 80.0, 100.0, 120.0)
Y_BOTTOM = 1e-8


def curve(surface, v0, alpha_w, condition):
    """``(u0, P_G)`` on the surface's ``u0`` nodes; P_G at the floor is NaN (not drawn)."""
    u = surface.mean_speed.copy()
    p = np.asarray(surface.probability(u, np.full(u.size, float(v0)),
                                       np.full(u.size, float(alpha_w)), condition)[0],
                   dtype=float)
    p = np.where(p <= PROBABILITY_FLOOR * (1.0 + 1e-6), np.nan, p)
    return u, p


def _threshold_lines(ax, policy, surfaces, condition):
    if policy == "risk":
        for (label, level), style in zip(RISK_LEVELS, ("--", "-.")):
            ax.axhline(level, color="0.3", ls=style, lw=1.0, label=f"risk: {label} {level:g}",
                       gid=f"threshold:risk:{level:g}")
        return
    if policy not in SCHEMES:
        raise ValueError(f"policy: unknown policy {policy!r}; known: {', '.join(POLICY_NAMES)}")
    seen = set()
    colours = {"ADVISORY": "#b8860b", "RESTRICTED": "#e6550d", "CLOSED": "#a50f15"}
    for s in surfaces:
        for action in scheme_actions(s.vehicle_class, condition, s):
            if action.scheme != policy:
                continue
            for level, mean in action.equivalent_mean.items():
                key = (level, round(mean, 6))
                if key in seen or not math.isfinite(mean):
                    continue
                seen.add(key)
                raw = action.thresholds[level]
                what = f"gust {raw:g} m/s ~ mean {mean:.1f}" if action.statistic == "max_gust" \
                    else f"mean {raw:g} m/s"
                ax.axvline(mean, color=colours[level], ls="--", lw=1.0,
                           label=f"{policy} [{action.table}] {level}: {what}",
                           gid=f"threshold:{policy}:{level}:{mean:.6g}")


def _new_axes(title):
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib.figure import Figure
    fig = Figure(figsize=(7.5, 5.2))
    ax = fig.add_subplot(1, 1, 1)
    ax.set_yscale("log")
    ax.set_ylim(Y_BOTTOM, 1.5)
    ax.set_xlabel("mean wind speed u0 (m/s, 10-min mean at the surface's reference height)")
    ax.set_ylabel("P_G (failure probability per gust)")
    ax.set_title(title, fontsize=10)
    ax.grid(True, which="both", alpha=0.25)
    return fig, ax


def class_figure(surfaces, condition, v0, alpha_w=0.0, policy="risk"):
    """A Figure with one line per surface (class) at ``v0`` (m/s) and ``alpha_w`` (rad).

    Each class line has ``gid`` ``class:<name>``; threshold lines ``threshold:...``.
    """
    fig, ax = _new_axes(f"P_G per class, {condition} road, v0 = {v0 * 3.6:.0f} km/h, "
                        f"alpha_w = {math.degrees(alpha_w):.0f} deg, policy {policy}")
    for s in surfaces:
        if condition not in s.conditions:
            continue
        u, p = curve(s, v0, alpha_w, condition)
        ax.plot(u, p, marker=".", label=f"{s.vehicle_class} ({s.metadata.get('model', '?')})",
                gid=f"class:{s.vehicle_class}")
    _threshold_lines(ax, policy, surfaces, condition)
    ax.legend(fontsize=7, loc="lower right")
    return fig


def speed_figure(surface, condition, speeds, alpha_w=0.0, policy="risk"):
    """A Figure for one class with one line per vehicle speed (m/s); gids ``speed:<km/h>``."""
    fig, ax = _new_axes(f"P_G of the {surface.vehicle_class}, {condition} road, alpha_w = "
                        f"{math.degrees(alpha_w):.0f} deg, policy {policy}")
    for v in speeds:
        u, p = curve(surface, v, alpha_w, condition)
        ax.plot(u, p, marker=".", label=f"v0 = {v * 3.6:.0f} km/h", gid=f"speed:{v * 3.6:.0f}")
    _threshold_lines(ax, policy, [surface], condition)
    ax.legend(fontsize=7, loc="lower right")
    return fig


def save_figure(fig, path, dpi=110):
    """Write ``fig`` as PNG to ``path`` atomically; returns the path."""
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    write_atomic(path, lambda fh: fig.savefig(fh, format="png", dpi=dpi, bbox_inches="tight"))
    return path


def plot_curves(surfaces, out_dir, condition="dry", vehicle_speed=60.0 / 3.6, alpha_w=0.0,
                policy="risk", per_speed=False, speeds=None):
    """Write the characteristic-curve PNGs into ``out_dir``; returns their paths.

    ``per_speed``: one PNG per class with a line per speed (``speeds`` in m/s, default
    ``DEFAULT_SPEEDS_KMH`` inside the surface's axis); else one PNG with a line per class.
    """
    if policy not in POLICY_NAMES:
        raise ValueError(f"policy: unknown policy {policy!r}; known: {', '.join(POLICY_NAMES)}")
    have = [s for s in surfaces if condition in s.conditions]
    if not have:
        raise ValueError(f"condition {condition!r} is on none of the surfaces "
                         f"({', '.join(s.vehicle_class for s in surfaces)})")
    deg = f"{math.degrees(alpha_w):.0f}"
    paths = []
    if per_speed:
        for s in have:
            vs = speeds if speeds is not None else [
                v / 3.6 for v in DEFAULT_SPEEDS_KMH
                if s.vehicle_speed[0] <= v / 3.6 <= s.vehicle_speed[-1] + 1e-9]
            fig = speed_figure(s, condition, vs, alpha_w, policy)
            paths.append(save_figure(fig, os.path.join(
                out_dir, f"curves_{s.vehicle_class}_{condition}_{deg}deg_{policy}.png")))
    else:
        fig = class_figure(have, condition, vehicle_speed, alpha_w, policy)
        paths.append(save_figure(fig, os.path.join(
            out_dir, f"curves_{condition}_{vehicle_speed * 3.6:.0f}kmh_{deg}deg_{policy}.png")))
    return paths
