"""Rebuild chosen columns of a shipped dynamic surface with the code as it is now.

``python scripts/rebuild_surface_columns.py FILE [--columns IV,IA,IC ...]
[--bound-without-estimate] [--reason TEXT]``

For a fix that changes a few columns of a surface whose full build takes hours: each column
(all u0 at one v0, alpha_w, condition) is rebuilt through the build's own column code
(``cw_ros.surfaces.dynamic.rebuild_column``: the file's recorded settings, seed and
roughness, what a full build would give there), its estimate and bound stored as the
builder stores them (floor, bound >= estimate, cumulative maximum along u0), and the file is
written atomically (float32, as shipped). The metadata keep the original build's record and gain a
``patched`` list entry: the columns, the reason, the limit-state calls, the methods, the code
version and this command. ``test/test_shipped_dynamic_surfaces.py`` rebuilds patched
columns like any other.

``--bound-without-estimate``: the columns holding a point whose upper bound is above 1e-3
while its estimate is below 1e-6 (the zero-failure bound 1.5e-2 of a stagnated subset
simulation where g was constant but for its rounding, ``dynamic.G_CONSTANT_RTOL``).
"""

import argparse
import collections
import pathlib
import shlex
import sys
import tempfile

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def bound_without_estimate(surface):
    """Columns ``(iv, ia, ic)`` with a point bounded above 1e-3 at an estimate below 1e-6."""
    bad = (surface.probability_upper_table > 1e-3) & (surface.probability_table < 1e-6)
    return sorted({tuple(int(i) for i in idx[1:]) for idx in np.argwhere(bad)})


def rebuild_column(surface, index, work):
    """``(estimate, bound, calls, methods)`` of one column, as the builder stores them."""
    from cw_ros.surfaces import dynamic
    p, up, records = dynamic.rebuild_column(surface, index, work)
    return (p, up, sum(r["n_calls"] for r in records),
            dict(collections.Counter(r["method"] for r in records)))


def main(argv=None):
    """Rebuild the columns, write the file; returns the exit status."""
    from cw_ros.batch.generate import code_version
    from cw_ros.surfaces import load_surface
    from cw_ros.surfaces.io import save_surface
    from cw_ros.surfaces.surface import Surface
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("file", type=pathlib.Path)
    parser.add_argument("--columns", nargs="*", default=[], metavar="IV,IA,IC")
    parser.add_argument("--bound-without-estimate", action="store_true")
    parser.add_argument("--reason", default="")
    args = parser.parse_args(argv)
    s = load_surface(args.file)
    if s.metadata.get("model") != "dynamic":
        raise SystemExit(f"{args.file}: not a dynamic surface")
    columns = [tuple(int(x) for x in c.split(",")) for c in args.columns]
    if args.bound_without_estimate:
        columns += [c for c in bound_without_estimate(s) if c not in columns]
    if not columns:
        print(f"{args.file}: no column to rebuild")
        return 0
    p, up = s.probability_table.copy(), s.probability_upper_table.copy()
    calls, methods = 0, collections.Counter()
    with tempfile.TemporaryDirectory() as work:
        for index in columns:
            cp, cu, n, m = rebuild_column(s, index, work)
            iv, ia, ic = index
            print(f"  column v0 {s.vehicle_speed[iv] * 3.6:.0f} km/h, alpha_w "
                  f"{np.degrees(s.wind_angle[ia]):.0f} deg, {s.conditions[ic]}: max bound "
                  f"{up[:, iv, ia, ic].max():.3g} -> {cu.max():.3g}, {n} calls, {m}")
            p[:, iv, ia, ic], up[:, iv, ia, ic] = cp, cu
            calls += n
            methods.update(m)
    meta = s.copy_metadata()
    meta.setdefault("patched", []).append({
        "columns": [list(c) for c in columns], "index": "(i_v, i_a, i_c)",
        "reason": args.reason, "limit_state_calls": int(calls), "methods_used": dict(methods),
        "code_version": code_version(),
        "command": "python scripts/rebuild_surface_columns.py " + shlex.join(
            sys.argv[1:] if argv is None else argv)})
    out = Surface(s.vehicle_class, s.mean_speed, s.vehicle_speed, s.wind_angle, s.conditions,
                  p, up, meta)
    save_surface(out, args.file, probability_dtype=np.float32)
    print(f"{args.file}: {len(columns)} column(s) rebuilt, {calls} limit-state calls")
    return 0


if __name__ == "__main__":
    sys.exit(main())
