"""The garbage collector's pauses in the live statistics at the nodes' default settings.

20 anemometers at 50 Hz (1000 samples/s) with the default 10-min averaging window: the window
holds 600 000 entries.  CPython's cyclic collector stops the process for every collection; a
*full* collection walks every object it tracks, and while it runs no sample is taken and no
warning published.  The live statistics keep each window entry as a plain tuple of numbers,
which the collector untracks at its first collection (``cw_ros/wind/rolling.py``, ``STAMP``).
The baseline a user would write, and what the code did before, keeps them as ``Sample``
(NamedTuple) instances: the collector never untracks an instance of a tuple subclass, every
entry that survives counts towards the next full collection, and each full collection walks
all of them.

Each layout runs in a fresh interpreter (the collector is per process), the same synthetic
wind through the same ``RollingWindStatistics`` code: only the entries' type differs (the
baseline's window deque turns each appended tuple into a ``Sample``).  Printed: the full
collections from the start (a node's start, or a sensor's return after an outage: while the
windows fill the process gains tracked objects and the collector runs; once they are full each
new entry replaces an evicted one and, with either layout, hardly a collection runs), their
pauses, and what one full collection costs with the windows full (forced at the end: what any
later full collection costs, whatever triggers it).  A third run freezes the objects that exist
once the statistics are built (``gc.freeze()``, as ``cw_ros.nodes.common.spin_nodes`` does once
the nodes are started): the windows' deques are then never walked.

.venv/bin/python bench/bench_gc.py [MINUTES]   (minutes of data, default 40; each of the three runs
takes about 4 s of CPU per 10 min of data on this machine)
"""

import gc
import json
import math
import pathlib
import subprocess
import sys
import time
from collections import deque

ROOT = pathlib.Path(__file__).resolve().parents[1]
N_ANEMOMETERS, RATE_HZ, WINDOW = 20, 50.0, 600.0


def run(layout, minutes):
    """Feed ``minutes`` of data; return the full collections as (data time s, pause s)."""
    sys.path.insert(0, str(ROOT))
    from cw_ros.wind.rolling import Sample
    from cw_ros.wind.statistics import RollingWindStatistics

    class SampleWindow(deque):
        """The baseline's window: each entry a Sample instance."""

        def append(self, entry):
            super().append(Sample(*entry))

    stats = [RollingWindStatistics(window=WINDOW) for _ in range(N_ANEMOMETERS)]
    if layout == "baseline":
        for s in stats:
            s._win = SampleWindow()
    if layout == "frozen":   # as the nodes do once started (cw_ros.nodes.common.spin_nodes)
        gc.freeze()
    clock = {"t": 0.0, "start": 0.0}
    full = []

    def on_collection(phase, info):
        if phase == "start":
            clock["start"] = time.perf_counter()
        elif info["generation"] == 2:
            full.append((clock["t"], time.perf_counter() - clock["start"]))

    gc.callbacks.append(on_collection)
    t0, dt = 1.7e9, 1.0 / RATE_HZ
    cpu = time.process_time()
    for k in range(int(minutes * 60 * RATE_HZ)):
        t = t0 + k * dt
        clock["t"] = k * dt
        for i, s in enumerate(stats):
            # a gusty 12 m/s: two periods, a phase per anemometer
            u = 12.0 + 2.0 * math.sin(0.7 * k * dt + i) + 1.0 * math.sin(3.1 * k * dt + 2 * i)
            s.update(t, u, 1.0 + 0.1 * math.sin(0.05 * k * dt), math.nan)
    gc.callbacks.remove(on_collection)
    cpu = time.process_time() - cpu
    gc.collect()   # the young objects first: then the cost of a full collection itself
    start = time.perf_counter()
    gc.collect()
    return {"full": full, "cpu": cpu, "forced": time.perf_counter() - start,
            "entries": sum(len(s._win) for s in stats)}


def main():
    if len(sys.argv) > 2 and sys.argv[1] == "--run":
        print(json.dumps(run(sys.argv[2], float(sys.argv[3]))))
        return
    minutes = float(sys.argv[1]) if len(sys.argv) > 1 else 40.0
    print(f"{N_ANEMOMETERS} anemometers x {RATE_HZ:.0f} Hz, window {WINDOW:.0f} s, "
          f"{minutes:.0f} min of data from the start")
    results = {}
    for layout in ("baseline", "shipped", "frozen"):
        out = subprocess.run([sys.executable, __file__, "--run", layout, str(minutes)],
                             capture_output=True, text=True, check=True).stdout
        results[layout] = r = json.loads(out.splitlines()[-1])
        pauses = [p for _, p in r["full"]]
        r["total"] = sum(pauses)
        label = {"baseline": "entries as Sample instances (baseline)",
                 "shipped": "entries as plain tuples (the statistics)",
                 "frozen": "plain tuples and gc.freeze() once started (the nodes)"}[layout]
        print(f"{label}: {r['entries']} entries; {len(pauses)} full collections "
              f"(at {', '.join(f'{t:.0f}' for t, _ in r['full'])} s of data), longest "
              f"{1e3 * max(pauses, default=0):.0f} ms, {1e3 * r['total']:.0f} ms in all; "
              f"one with the windows full {1e3 * r['forced']:.0f} ms (CPU {r['cpu']:.1f} s)")
    base = results["baseline"]
    for layout in ("shipped", "frozen"):
        new = results[layout]
        print(f"{layout} / baseline: pauses in all {new['total'] / base['total']:.2f}, longest "
              f"{max((p for _, p in new['full']), default=0) / max(p for _, p in base['full']):.2f}"
              f", one full collection with the windows full {new['forced'] / base['forced']:.3f}")

if __name__ == "__main__":
    main()
