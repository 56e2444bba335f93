"""Throughput of `crosswind bags analyze` against the plain read-and-deserialise rate of the
same bag with rosbags' AnyReader (the floor any analysis of the bag pays), in one process.

analyze is timed three ways on the same bag: the default (one-pass statistics of
cw_ros.wind.batch_statistics where the bag allows it), with the streaming statistics
(batch_statistics=False: RollingWindStatistics sample by sample, the path before the one-pass
statistics) and writing its outputs as the command does (analysis bag and timeline, no plot).

analyze is also timed with ``bulk=False`` (every sample through the timers, the scheduler and
the skipping monitor one by one: the path before cw_ros.batch.quiet).

.venv/bin/python bench/bench_bags.py [--cpu] [BAG] [SITE]   (default: the shipped storm and
site; --cpu: CPU time of the process instead of wall time, for a loaded machine)
"""

import pathlib
import sys
import tempfile
import time

from rosbags.highlevel import AnyReader

from cw_ros.batch.analyze import analyze
from cw_ros.bags.reader import read_messages
from cw_ros.bags.types import typestore

ROOT = pathlib.Path(__file__).resolve().parents[1]


CLOCK = time.perf_counter   # --cpu: time.process_time (CPU time of this process)


def best_of(n, fn):
    times = []
    for _ in range(n):
        start = CLOCK()
        value = fn()
        times.append(CLOCK() - start)
    return min(times), value


def main():
    global CLOCK
    args = [a for a in sys.argv[1:] if a != "--cpu"]
    if len(args) != len(sys.argv) - 1:
        CLOCK = time.process_time
    bag = pathlib.Path(args[0]) if args else ROOT / "data" / "demo_storm"
    site = pathlib.Path(args[1]) if len(args) > 1 else \
        ROOT / "config" / "sites" / "demo_viaduct.yaml"
    store = typestore()

    def rosbags_read():
        n = 0
        with AnyReader([bag], default_typestore=store) as reader:
            for connection, _, raw in reader.messages():
                reader.deserialize(raw, connection.msgtype)
                n += 1
        return n

    def own_read():
        return sum(1 for _ in read_messages(bag))

    def run_analyze():
        return analyze(bag, site, plot=False)

    def run_streaming():
        return analyze(bag, site, plot=False, batch_statistics=False)

    def run_per_sample():
        return analyze(bag, site, plot=False, bulk=False)

    def run_written():
        with tempfile.TemporaryDirectory() as tmp:
            return analyze(bag, site, plot=False, out=tmp)

    t_rosbags, n = best_of(3, rosbags_read)
    t_own, n_own = best_of(3, own_read)
    run_analyze()      # loads the numba caches and the surfaces' imports once
    t_analyze, result = best_of(3, run_analyze)
    t_per_sample, per_sample = best_of(2, run_per_sample)
    t_streaming, streamed = best_of(2, run_streaming)
    t_written, written = best_of(2, run_written)
    assert n == n_own == result.samples == streamed.samples == written.samples == \
        per_sample.samples, \
        (n, n_own, result.samples)
    print(f"bag {bag} ({n} WindSample messages), site {site.name}; "
          f"{'CPU time of this process' if CLOCK is time.process_time else 'wall time'}, "
          "best of 2-3")
    print(f"{'step':<46} {'samples/s':>12} {'ratio':>8}")
    print(f"{'rosbags AnyReader read + deserialise (baseline)':<46} {n / t_rosbags:12.0f} "
          f"{1.0:8.2f}")
    print(f"{'cw_ros.bags.reader (streaming, damage-tolerant)':<46} {n / t_own:12.0f} "
          f"{t_rosbags / t_own:8.2f}")
    print(f"{'crosswind bags analyze (risk policy, no plot)':<46} {n / t_analyze:12.0f} "
          f"{t_rosbags / t_analyze:8.3f}")
    print(f"{'  the same, quiet stretches sample by sample':<46} {n / t_per_sample:12.0f} "
          f"{t_rosbags / t_per_sample:8.3f}")
    print(f"{'  the same, streaming statistics':<46} {n / t_streaming:12.0f} "
          f"{t_rosbags / t_streaming:8.3f}")
    print(f"{'  the same, writing analysis bag + timeline':<46} {n / t_written:12.0f} "
          f"{t_rosbags / t_written:8.3f}")
    counts = next(iter(result.evaluations.values()))
    print(f"analyze covers {(result.end - result.start) / t_analyze:.0f} s of recorded storm per "
          f"wall second ({len(result.policies)} policy, "
          f"{len(result.series['time'])} statistics snapshots: {counts['evaluated']} full engine "
          f"evaluations, {counts['skipped']} skipped as repeats; class levels "
          f"{counts['levels_proved']} proved by the bound, {counts['levels_computed']} "
          f"looked up; speed limits {counts['limits_proved']} proved, "
          f"{counts['limits_computed']} scanned; {result.bulk_samples} of {result.samples} "
          "samples applied in quiet stretches)")
    if not args:
        archive()


def archive(years=2.0):
    """A met mast's 10-min archive of ``years``: analyze against the read of the same bag."""
    import numpy as np
    import yaml

    from cw_ros.bags.synth import write_bag
    rng = np.random.default_rng(1)
    t = 1.7e9 + np.arange(0.0, years * 365.25 * 86400.0, 600.0)
    x = np.zeros(t.size)   # log mean wind: AR(1) between calm and storm (about 1-25 m/s)
    noise = rng.standard_normal(t.size)
    for i in range(1, t.size):
        x[i] = 0.995 * x[i - 1] + 0.03 * noise[i]
    u = 8.0 * np.exp(x)
    with tempfile.TemporaryDirectory() as tmp:
        bag = pathlib.Path(tmp) / "archive"
        write_bag(bag, {"mast": (t, u, np.full(t.size, np.radians(90.0)), 1.5 * u)},
                  {"mast": "/archive/wind"})
        site = yaml.safe_load((ROOT / "config" / "sites" / "demo_viaduct.yaml").read_text())
        site["anemometers"] = [{"id": "mast", "topic": "/archive/wind", "height": 10.0,
                                "roughness_length": 0.05, "stale_after": 900.0}]
        for c in site["classes"].values():
            if "surface" in c:
                c["surface"] = str((ROOT / "config" / "sites" / c["surface"]).resolve())
        (pathlib.Path(tmp) / "site.yaml").write_text(yaml.safe_dump(site))
        t_read, n = best_of(3, lambda: sum(1 for _ in read_messages(bag)))
        t_an, result = best_of(1, lambda: analyze(bag, pathlib.Path(tmp) / "site.yaml",
                                                   plot=False))
        t_out, _ = best_of(1, lambda: analyze(bag, pathlib.Path(tmp) / "site.yaml",
                                              plot=False, out=pathlib.Path(tmp) / "out"))
    print(f"\n10-min archive of {years:g} years ({n} samples, max mean "
          f"{u.max():.1f} m/s), site demo_viaduct with one 10-min station:")
    print(f"  read {n / t_read:10.0f} samples/s; analyze {n / t_an:8.0f} samples/s "
          f"({t_an:.1f} s in all, ratio {t_read / t_an:.3f}; writing analysis bag + "
          f"timeline {t_out:.1f} s); "
          f"{sum(len(c) for c in result.changes.values())} level changes; "
          f"{result.evaluations['risk']}")


if __name__ == "__main__":
    main()
