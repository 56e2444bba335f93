"""The live chain under load: 20 anemometers at 50 Hz (1000 samples/s) over loopback into
`bringup` (wind_stats + wind_warning, real time).

Three processes: this one publishes the samples, the chain decides, a *listener* process
(this file with ``--listen``) takes the chain's outputs and stamps their arrival the moment its
executor hands them over; it does nothing else, so its own queue adds next to nothing (a
driver that publishes 1000 samples/s and listens in the same Python process measures its own
backlog, not the chain's).  All three use the same system clock (``time.time``).

The wind: anemometer a00 steps between 6 and 30 m/s every 10 s (a square wave), the other 19
blow 6 m/s.  With the bench's 10-s window, 0.5-s publish period, hold time 0 and the risk
policy, the 10-s mean of a00 ramps across every class's thresholds on each step, so one
120-s run gives about 120 decision changes (counted offline with the same scheduler and
monitor: ``python bench/bench_nodes.py --count``).

Prints, in one run per configuration:

- sample -> WindStatistics: from the publication of the sample that closes a statistics
  period (the first sample stamped at or after the boundary) to the arrival of that period's
  WindStatistics, p50 and p99 over every anemometer;
- sample -> WindWarning on a change: the same for the WindWarning whose levels differ from the
  previous one (the decisions the signs act on; heartbeats are not counted), n >= 100;
  each with its maximum too (a stop of the process, such as a compile at the first Weibull
  fit, shows there first);
- the DDS one-way baseline in the same run, under the same load: a WindSample from this
  process to the listener every 20 ms, stamped when published, from arrival;
- CPU of the chain's process(es) (user + system from /proc, % of one core) and memory, and
  the CPU of the statistics and decisions alone (the same input through the same scheduler
  and monitor in this process, no ROS): the rest is rclpy's per-message cost.

Configurations: ``bringup`` (both nodes in one process, statistics handed over directly) and,
the baseline a user would otherwise choose, ``wind_stats`` and ``wind_warning`` as two
processes over DDS.

.venv/bin/python bench/bench_nodes.py [SECONDS] [--bringup-only]   (workspace sourced; default
120 s each; ``--bringup-only``: the bringup configuration alone, for quick before/after runs)
The machine's load matters (``uptime`` is printed): on a shared machine say so with the figures.
"""

import json
import math
import os
import pathlib
import random
import subprocess
import sys
import tempfile
import time

import numpy as np
import yaml

ROOT = pathlib.Path(__file__).resolve().parents[1]
os.environ.setdefault("ROS_DOMAIN_ID", str(random.randint(1, 101)))
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"

N_ANEMOMETERS, RATE_HZ = 20, 50.0
CALM, STORM, STEP_EVERY = 6.0, 30.0, 10.0     # m/s, m/s, s: a00's square wave
PUBLISH_PERIOD, WINDOW = 0.5, 10.0            # s: the bench's statistics settings
PROBE_EVERY = 1                               # rounds (20 ms) between two DDS probes
CLASSES = ("car", "van", "bus", "truck", "car_trailer", "car_light_trailer")


def anemometer_ids():
    return [f"a{i:02d}" for i in range(N_ANEMOMETERS)]


def wind_speed(i, t, k):
    """Speed of anemometer ``i`` at stamp ``t`` (round ``k``), m/s."""
    if i == 0:
        return STORM if (t / STEP_EVERY) % 2.0 >= 1.0 else CALM
    return CALM + 0.5 * math.sin(k + i)


def write_config(folder):
    """The bench's site file and parameter file (hold time 0: every crossing is a change)."""
    site = {
        "site_id": "bench", "bearing_deg": 0.0, "two_way": True, "exposed_length": 500.0,
        "stale_after": 10.0, "hold_time": 0.0, "fail_safe_recovery": 0.0, "policy": "risk",
        "anemometers": [{"id": a, "topic": f"/bench/wind/{a}", "height": 10.0,
                         "roughness_length": 0.05} for a in anemometer_ids()],
        "classes": {n: {"reference_speed_kmh": 80.0,
                        "surface": str(ROOT / "config/surfaces" / f"{n}.npz")} for n in CLASSES},
    }
    (folder / "site.yaml").write_text(yaml.safe_dump(site, sort_keys=False))
    params = {"wind_stats": {"ros__parameters": {"site_file": str(folder / "site.yaml"),
                                                 "window": WINDOW,
                                                 "publish_period": PUBLISH_PERIOD}},
              "wind_warning": {"ros__parameters": {"site_file": str(folder / "site.yaml")}}}
    (folder / "params.yaml").write_text(yaml.safe_dump(params))
    return folder / "site.yaml", folder / "params.yaml"


def count_offline(seconds):
    """Decision changes of one run, from the same scheduler and monitor as the nodes."""
    sys.path.insert(0, str(ROOT))
    from cw_ros.warning.chain import StatisticsSettings, build_monitor, build_scheduler
    from cw_ros.warning.site import load_site
    site_file, _ = write_config(pathlib.Path(tempfile.mkdtemp(prefix="bench_nodes.")))
    site = load_site(site_file)
    scheduler = build_scheduler(site, StatisticsSettings(PUBLISH_PERIOD, WINDOW))
    _, monitor = build_monitor(site)
    t0, changes = math.floor(time.time()), 0
    for k in range(int(seconds * RATE_HZ)):
        t = t0 + k / RATE_HZ
        for i, a in enumerate(anemometer_ids()):
            for aid, boundary, snap in scheduler.add_sample(a, t, wind_speed(i, t, k),
                                                           math.pi / 2, math.nan, now=t)[1]:
                changes += monitor.on_snapshot(aid, snap, boundary)[1]
    return changes


# ------------------------------------------------------------------------------ listener
def listen(out, seconds):
    """Take the chain's outputs for ``seconds`` and write their arrival times to ``out``."""
    import rclpy
    from cw_msgs.msg import WindSample, WindStatistics, WindWarning
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    sys.path.insert(0, str(ROOT))
    from cw_ros.nodes.common import STATISTICS_QOS, WARNING_QOS
    rclpy.init()
    node = rclpy.create_node("bench_listener")
    stats, warnings, probes = [], [], []

    def stamp(m):
        return m.header.stamp.sec + m.header.stamp.nanosec * 1e-9

    node.create_subscription(WindStatistics, "wind_statistics", lambda m: stats.append(
        (time.time(), m.header.frame_id, stamp(m))), STATISTICS_QOS)
    node.create_subscription(WindWarning, "wind_warning", lambda m: warnings.append(
        (time.time(), stamp(m), [int(v.level) for v in m.vehicles], bool(m.fail_safe))),
        WARNING_QOS)
    node.create_subscription(WindSample, "/bench/probe", lambda m: probes.append(
        time.time() - stamp(m)), QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE))
    ready = pathlib.Path(out + ".ready")
    ready.write_text("")
    deadline = time.time() + seconds
    while time.time() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
    tmp = pathlib.Path(out + ".part")
    tmp.write_text(json.dumps({"stats": stats, "warnings": warnings, "probes": probes}))
    tmp.replace(out)     # atomically: the driver reads only a complete file
    node.destroy_node()
    rclpy.try_shutdown()


# ------------------------------------------------------------------------------ driver
def cpu_seconds(pid):
    fields = pathlib.Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def memory(pid):
    status = dict(line.split(":", 1) for line in
                  pathlib.Path(f"/proc/{pid}/status").read_text().splitlines() if ":" in line)
    return int(status["VmRSS"].split()[0]) / 1024


def percentiles(values):
    values = np.asarray(values) * 1e3
    if not values.size:
        return "(none)"
    return f"p50 {np.percentile(values, 50):7.2f} ms   p99 {np.percentile(values, 99):7.2f} ms" \
           f"   max {values.max():7.2f} ms   (n = {values.size})"


def start(folder, name, *args):
    log = open(folder / f"{name}.log", "w")
    return subprocess.Popen([sys.executable, *map(str, args)], stdout=log,
                            stderr=subprocess.STDOUT)


def main():
    if "--listen" in sys.argv:
        i = sys.argv.index("--listen")
        return listen(sys.argv[i + 1], float(sys.argv[i + 2]))
    seconds = float(next((a for a in sys.argv[1:] if not a.startswith("-")), 120.0))
    if "--count" in sys.argv:
        print(f"decision changes offline in {seconds:.0f} s: {count_offline(seconds)}")
        return
    tmp = pathlib.Path(tempfile.mkdtemp(prefix="bench_nodes."))
    _, params = write_config(tmp)
    node = ("-m", "cw_ros.nodes.")
    configurations = (
        ("bringup (one process, statistics handed over directly)",
         lambda: [start(tmp, "bringup", node[0], node[1] + "bringup", params)]),
        ("wind_stats and wind_warning as two processes (over DDS)",
         lambda: [start(tmp, exe, node[0], node[1] + exe, "--ros-args", "--params-file", params)
                  for exe in ("wind_stats", "wind_warning")]))
    print(f"uptime: {subprocess.run(['uptime'], capture_output=True, text=True).stdout.strip()}"
          f"  ({os.cpu_count()} cores)")
    if "--bringup-only" in sys.argv:
        configurations = configurations[:1]
    for label, launch in configurations:
        print(f"== {label}", flush=True)
        run(tmp, launch(), seconds)
    # where the chain's CPU goes: the same input through the same scheduler and monitor in
    # this process, without ROS (the rest of the chain's CPU is rclpy: take, deserialise,
    # executor, publish)
    cpu = time.process_time()
    count_offline(30.0)
    cpu = time.process_time() - cpu
    print(f"statistics + decisions alone (no ROS, same input, 30 s): {100 * cpu / 30.0:.1f} % "
          "of one core")
    print(f"uptime: {subprocess.run(['uptime'], capture_output=True, text=True).stdout.strip()}")


def run(folder, chain, seconds):
    """Drive the chain (a list of processes) for ``seconds``; print latencies and CPU."""
    import rclpy
    from cw_msgs.msg import WindSample
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    sys.path.insert(0, str(ROOT))
    from cw_ros.nodes.common import SENSOR_QOS
    out = folder / f"listened.{chain[0].pid}.json"
    settle = 15.0
    listener = start(folder, "listener", __file__, "--listen", out, seconds + 2 * settle)
    rclpy.init()
    driver = rclpy.create_node("bench_driver")
    ids = anemometer_ids()
    pubs = [driver.create_publisher(WindSample, f"/bench/wind/{a}", SENSOR_QOS) for a in ids]
    probe = driver.create_publisher(WindSample, "/bench/probe",
                                    QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE))
    deadline = time.time() + 60
    while time.time() < deadline and not (
            all(p.get_subscription_count() for p in pubs) and probe.get_subscription_count()
            and driver.count_publishers("wind_warning") and os.path.exists(f"{out}.ready")):
        time.sleep(0.05)
    time.sleep(1.0)
    closing = {a: ([], []) for a in ids}      # per anemometer: stamps, wall publish times
    cpu0, wall0 = sum(cpu_seconds(c.pid) for c in chain), time.time()
    msg, dt = WindSample(), 1.0 / RATE_HZ
    msg.direction, msg.gust = math.pi / 2, math.nan
    t_start, k = time.time(), 0
    while time.time() < t_start + seconds:
        for i, a in enumerate(ids):
            now = time.time()
            msg.header.stamp.sec, msg.header.stamp.nanosec = int(now), int(now % 1 * 1e9)
            msg.header.frame_id = a
            msg.speed = wind_speed(i, now, k)
            pubs[i].publish(msg)
            closing[a][0].append(now)
            closing[a][1].append(time.time())
        if k % PROBE_EVERY == 0:
            now = time.time()
            msg.header.stamp.sec, msg.header.stamp.nanosec = int(now), int(now % 1 * 1e9)
            probe.publish(msg)
        k += 1
        delay = t_start + k * dt - time.time()
        if delay > 0:
            time.sleep(delay)
    cpu1, wall1 = sum(cpu_seconds(c.pid) for c in chain), time.time()
    rss = sum(memory(c.pid) for c in chain)
    listener.wait(timeout=seconds + 4 * settle)
    driver.destroy_node()
    rclpy.try_shutdown()
    for c in chain:
        c.send_signal(2)
        try:
            c.wait(timeout=10)
        except subprocess.TimeoutExpired:
            c.kill()
    result = json.loads(out.read_text())

    def latency(anemometer, boundary, received):
        """From the publication of the sample that closed ``boundary`` to ``received``."""
        stamps, walls = closing[anemometer]
        j = np.searchsorted(stamps, boundary - 1e-6)    # the stamp went through the wire in ns
        return received - walls[j] if j < len(stamps) else None

    stat_lat = [x for r, a, b in result["stats"]
                if t_start + 1 < b < t_start + seconds - 1
                and (x := latency(a, b, r)) is not None]
    warn_lat, previous = [], None
    for r, b, levels, fail_safe in result["warnings"]:
        state = (levels, fail_safe)
        on_boundary = abs(b / PUBLISH_PERIOD - round(b / PUBLISH_PERIOD)) < 1e-4
        if previous is not None and state != previous and on_boundary \
                and t_start + 1 < b < t_start + seconds - 1:
            warn_lat.append(latency("a00", b, r))
        previous = state
    total = sum(len(v[0]) for v in closing.values())
    print(f"{N_ANEMOMETERS} anemometers x {RATE_HZ:.0f} Hz for {seconds:.0f} s: {total} samples "
          f"({total / seconds:.0f}/s); publish period {PUBLISH_PERIOD} s, window {WINDOW} s")
    print(f"DDS one-way baseline (sample to listener):    {percentiles(result['probes'])}")
    print(f"sample -> WindStatistics:                      {percentiles(stat_lat)}")
    print(f"sample -> WindWarning (decision changed):      {percentiles(warn_lat)}")
    base = np.median(result["probes"])
    if stat_lat and warn_lat:
        print(f"p50 ratio to the DDS baseline: statistics {np.median(stat_lat) / base:.1f}, "
              f"warning {np.median(warn_lat) / base:.1f}")
    print(f"chain CPU {100 * (cpu1 - cpu0) / (wall1 - wall0):.0f} % of one core "
          f"({len(chain)} process(es)), resident memory {rss:.0f} MiB", flush=True)


if __name__ == "__main__":
    main()
