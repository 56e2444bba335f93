"""``crosswind surfaces explain``: one grid point's story from a build's MCAP log.

``explain LOG --u0 U --v0 V [--alpha DEG] [--condition C] [--plot PNG]`` reads the log of
``cw_ros.batch.build_log``.

Prints the method, the samples, the estimate with its bound, the design point in physical
units, and plots the logged time histories (design point and first failing samples) as a PNG.
u0 in m/s, v0 in km/h, alpha_w in degrees (the edges people read); the nearest grid point is
taken and said.
"""

import math
from pathlib import Path

import numpy as np

UNITS = {"A": "m/s", "T": "s"}
PANELS = (("u", "wind u (m/s)"), ("side_force", "side force (N)"),
          ("trailer_side_force", "trailer side force (N)"), ("y", "lateral offset y (m)"),
          ("psi", "yaw psi (rad)"), ("steer", "steering (rad)"), ("fz_", "wheel loads (N)"),
          ("y_c", "coach body lateral y_c (m)"), ("phi_c", "coach body roll phi_c (rad)"),
          ("q_", "wheel loads per side (N)"))


def register(sub):
    """Add ``explain`` to the ``surfaces`` actions."""
    e = sub.add_parser("explain", help="print and plot one grid point of a build log")
    e.add_argument("log", type=Path, help="build log (rosbag2 folder, <out>/build_logs/<class>)")
    e.add_argument("--u0", type=float, required=True, help="mean wind, m/s")
    e.add_argument("--v0", type=float, required=True, help="vehicle speed, km/h")
    e.add_argument("--alpha", type=float, default=0.0, help="wind angle alpha_w, degrees")
    e.add_argument("--condition", default=None, help="road condition (default: the first)")
    e.add_argument("--plot", type=Path, default=None,
                   help="PNG of the time histories (default: <log>.<point>.png beside the log)")
    e.set_defaults(func=run_explain)


def read_point(log, u0, v0, alpha, condition=None):
    """The nearest grid point's ``SurfaceBuildPoint`` and its ``SurfaceBuildHistory`` messages."""
    from cw_ros.bags.reader import read_messages
    from cw_ros.batch.build_log import HISTORIES_TOPIC, POINTS_TOPIC

    points = [m.message for m in read_messages(log, topics=[POINTS_TOPIC])]
    if not points:
        raise ValueError(f"{log}: no {POINTS_TOPIC} messages (not a surface build log)")
    conditions = sorted({p.condition for p in points}, key=[p.condition for p in points].index)
    condition = conditions[0] if condition is None else condition
    if condition not in conditions:
        raise ValueError(f"--condition {condition!r}: the log has {', '.join(conditions)}")
    candidates = [p for p in points if p.condition == condition]
    scale = (1.0, 3.6, math.degrees(1.0))   # compare in the units given

    def distance(p):
        return ((p.u0 - u0) / scale[0]) ** 2 + (p.v0 * 3.6 - v0) ** 2 / 100.0 + (
            math.degrees(p.wind_angle) - alpha) ** 2 / 100.0
    best = min(candidates, key=distance)
    histories = [m.message for m in read_messages(log, topics=[HISTORIES_TOPIC])
                 if m.message.u0 == best.u0 and m.message.v0 == best.v0
                 and m.message.wind_angle == best.wind_angle
                 and m.message.condition == best.condition]
    return best, histories


def _physical(names, x):
    return ", ".join(f"{n} = {v:.4g}" + (f" {UNITS[n]}" if n in UNITS else "")
                     for n, v in zip(names, x))


def run_explain(args):
    """Print the story of one point and write its plot; returns the exit status."""
    p, histories = read_point(args.log, args.u0, args.v0, args.alpha, args.condition)
    names = list(p.variable_names)
    print(f"{p.vehicle_class}: grid point u0 {p.u0:g} m/s, v0 {p.v0 * 3.6:.0f} km/h, "
          f"alpha_w {math.degrees(p.wind_angle):.0f} deg, {p.condition}")
    print(f"  method: {p.method} (direction: {p.direction_source or '-'}), "
          f"{p.n_calls} limit-state calls, {p.lines} lines, "
          f"{p.multiple_crossings} with several crossings")
    cov = "n/a" if not math.isfinite(p.cov) else f"{p.cov:.3g}"
    print(f"  P_G = {p.pf:.3e}  (cov {cov}; one-sided {p.confidence:.0%} upper bound "
          f"{p.upper:.3e})")
    g = np.asarray(p.g)
    print(f"  samples recorded: {p.n_samples} ({int((g <= 0).sum())} failing), "
          f"g from {g.min():.3g} to {g.max():.3g}" if g.size else "  samples recorded: 0")
    if len(p.design_point):
        print(f"  design point (nearest recorded failure, |u| = {p.design_beta:.3f}): "
              + _physical(names, p.design_point))
    else:
        print("  design point: none (no failing sample recorded)")
    for h in histories:
        print(f"  history: {h.kind}, g = {h.g:.3g}, {h.n_steps} steps: "
              + _physical(names, h.x))
    if histories:
        path = args.plot or args.log.parent / (
            f"{args.log.name}.u{p.u0:g}_v{p.v0 * 3.6:.0f}_a{math.degrees(p.wind_angle):.0f}_"
            f"{p.condition}.png")
        plot_histories(histories, path, f"{p.vehicle_class}: u0 {p.u0:g} m/s, v0 "
                       f"{p.v0 * 3.6:.0f} km/h, alpha_w {math.degrees(p.wind_angle):.0f} deg, "
                       f"{p.condition}; P_G {p.pf:.2e}")
        print(f"  plot: {path}")
    return 0


def plot_histories(histories, path, title):
    """One panel per quantity, a line per logged sample (wheel loads: one line per wheel)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    first = list(histories[0].channels)
    panels = [(key, label) for key, label in PANELS
              if any(c == key or (key.endswith("_") and c.startswith(key)) for c in first)]
    fig, axes = plt.subplots(len(panels), 1, figsize=(8, 1.8 * len(panels)), sharex=True)
    styles = ("-", "--", ":", "-.")
    for k, h in enumerate(histories):
        colour = f"C{k}"
        channels = list(h.channels)
        values = np.asarray(h.values).reshape(len(channels), int(h.n_steps))
        t = values[channels.index("t")]
        for ax, (key, label) in zip(np.atleast_1d(axes), panels):
            wheels = [c for c in channels
                      if c == key or (key.endswith("_") and c.startswith(key))]
            for j, c in enumerate(wheels):   # one colour per sample, a line style per wheel
                ax.plot(t, values[channels.index(c)], lw=0.9, color=colour,
                        ls=styles[j % len(styles)],
                        label=f"{h.kind} {k}" if j == 0 else None)
            ax.set_ylabel(label, fontsize=8)
    np.atleast_1d(axes)[0].set_title(title, fontsize=9)
    np.atleast_1d(axes)[0].legend(fontsize=7)
    np.atleast_1d(axes)[-1].set_xlabel("t (s)")
    fig.tight_layout()
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    fig.savefig(tmp, format="png", dpi=90)
    plt.close(fig)
    tmp.replace(path)
