"""The operator page in a real browser (headless Chromium) while the shipped storm is replayed.

Across processes over real DDS: ``bringup`` (use_sim_time), ``operator_page`` (wall clock,
port 0), ``replay`` of ``data/demo_storm`` at rate 50 for its first 1300 s of data (the van
leaves its start-up fail-safe RESTRICTED at about 900 s), Chromium with the DevTools protocol on,
and an independent rclpy subscriber in the test process that keeps the last ``WindWarning``.
The page is loaded once; the van's level must change in its DOM without a reload (server
push), a screenshot is saved under ``tmp_path``, and once the replay ends (the data stop) the
page must say so, and the levels it shows must equal the last warning the subscriber received.

Chromium is Debian's package (``scripts/setup.sh`` installs it when apt can run); without it
the test skips with the reason.  The DevTools protocol is spoken with the ``websockets``
client (JSON-RPC over a WebSocket; ``Runtime.evaluate`` and ``Page.captureScreenshot``).
No wall-clock assertion: every wait is on a condition with a generous timeout.
"""

import base64
import itertools
import json
import pathlib
import re
import shutil
import subprocess
import sys
import time
import urllib.request

import pytest

from ros_helpers.chain import stop
from ros_helpers.graph import RosPeer

ROOT = pathlib.Path(__file__).resolve().parents[1]
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
pytestmark = pytest.mark.skipif(
    CHROMIUM is None, reason="Debian's chromium is not installed (scripts/setup.sh installs it "
                             "with apt-get when apt can run; here it could not)")
websockets_sync = pytest.importorskip("websockets.sync.client")

LEVELS_JS = """JSON.stringify({
  stale: document.getElementById('status').dataset.stale,
  status: document.getElementById('status').textContent,
  levels: Object.fromEntries([...document.querySelectorAll('tr.class-row')].map(
      r => [r.dataset.class, [Number(r.dataset.level), r.children[1].textContent]]))})"""


def run(module, log, *args):
    """A cw_ros node as a child process, its output to ``log`` (a file never fills up)."""
    return subprocess.Popen([sys.executable, "-m", f"cw_ros.nodes.{module}", *map(str, args)],
                            stdout=log.open("w"), stderr=subprocess.STDOUT, cwd=ROOT)


def wait_for(predicate, timeout, what, step=0.2, spin=None):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        if spin is not None:
            spin.spin_for(step)
        else:
            time.sleep(step)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


class DevTools:
    """A page target of Chromium over the DevTools protocol."""

    def __init__(self, url):
        self.ws = websockets_sync.connect(url, open_timeout=30, max_size=2**26)
        self.ids = itertools.count(1)

    def call(self, method, **params):
        n = next(self.ids)
        self.ws.send(json.dumps({"id": n, "method": method, "params": params}))
        while True:
            reply = json.loads(self.ws.recv(timeout=60))
            if reply.get("id") == n:
                if "error" in reply:
                    raise AssertionError(f"DevTools {method}: {reply['error']}")
                return reply["result"]

    def evaluate(self, expression):
        result = self.call("Runtime.evaluate", expression=expression, returnByValue=True)
        if "exceptionDetails" in result:
            raise AssertionError(f"in the page: {expression}: {result['exceptionDetails']}")
        return result["result"].get("value")

    def screenshot(self, path):
        data = self.call("Page.captureScreenshot", format="png")["data"]
        path.write_bytes(base64.b64decode(data))
        return path


def start_chromium(url, profile, log):
    proc = subprocess.Popen(
        [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
         "--disable-dev-shm-usage", f"--user-data-dir={profile}", "--remote-debugging-port=0",
         "--window-size=1200,1400", url],
        stdout=log.open("w"), stderr=subprocess.STDOUT)
    active = profile / "DevToolsActivePort"
    port = wait_for(lambda: active.exists() and active.read_text().split("\n")[0].strip(),
                    60, "Chromium's DevToolsActivePort")

    def page_target():
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=10) as r:
            targets = json.load(r)
        return next((t["webSocketDebuggerUrl"] for t in targets
                     if t["type"] == "page" and t["url"].startswith(url)), None)
    return proc, DevTools(wait_for(page_target, 60, "the page target"))


def test_page_follows_the_storm_live_and_says_when_the_data_stop(tmp_path):
    from cw_msgs.msg import WindWarning
    from cw_ros.messages import LEVEL_NAMES
    from cw_ros.nodes.common import WARNING_QOS

    logs = {name: tmp_path / f"{name}.log" for name in
            ("bringup", "page", "replay", "chromium")}
    procs = []
    chromium = devtools = None
    with RosPeer("page_test_subscriber") as peer:
        received = []
        peer.node.create_subscription(WindWarning, "wind_warning", received.append, WARNING_QOS)
        try:
            procs.append(run("bringup", logs["bringup"], ROOT / "config" / "bringup.yaml",
                             "--ros-args", "-p", "use_sim_time:=true"))
            page = run("operator_page", logs["page"], "--ros-args", "-p", "port:=0",
                       "-p", "stale_after:=3.0")
            procs.append(page)
            url = wait_for(lambda: re.search(r"operator page: (http://\S+)",
                                             logs["page"].read_text()), 60,
                           "the page's address in its log").group(1)
            chromium, devtools = start_chromium(url, tmp_path / "chromium-profile",
                                                logs["chromium"])
            wait_for(lambda: devtools.evaluate("document.getElementById('status') !== null"), 60,
                     "the page to load")
            # lockstep: the clock never leads the chain's statistics, so a loaded machine (the
            # suite runs on two workers) cannot make the anemometers falsely STALE; the fresh-
            # clone CI once saw the van held fail-safe for the whole replay without it
            replay = run("replay", logs["replay"], ROOT / "data" / "demo_storm", "--rate", "50",
                         "--duration", "1300", "--wait-for-subscribers", "30",
                         "--lockstep", "/wind_statistics", "--lockstep-timeout", "300")
            procs.append(replay)

            seen = []       # distinct van levels in the DOM, in order

            def van_changed():
                shown = json.loads(devtools.evaluate(LEVELS_JS))
                if "van" in shown["levels"]:
                    level = shown["levels"]["van"][0]
                    if not seen or seen[-1] != level:
                        seen.append(level)
                if shown["stale"] == "false":
                    seen_live.append(True)
                return len(seen) >= 2

            seen_live = []
            try:
                wait_for(van_changed, 180, "the van's level to change on the page", spin=peer)
            except AssertionError as exc:
                raise AssertionError(f"{exc}; van levels seen {seen}; last warning received: "
                                     f"{received[-1].vehicles[1] if received else None}")
            live = devtools.screenshot(tmp_path / "operator_page_live.png")
            assert live.stat().st_size > 10_000
            assert seen_live, "the page never showed live data"

            wait_for(lambda: replay.poll() is not None, 300, "the replay to end", spin=peer)
            assert replay.returncode == 0, logs["replay"].read_text()[-3000:]
            shown = wait_for(lambda: (lambda s: s if s["stale"] == "true" else None)(
                json.loads(devtools.evaluate(LEVELS_JS))), 60, "the page to say the data stopped",
                spin=peer)
            devtools.screenshot(tmp_path / "operator_page_stopped.png")
        finally:
            if devtools is not None:
                devtools.ws.close()
            if chromium is not None:
                chromium.terminate()
                chromium.wait(30)
            for proc in reversed(procs):
                stop(proc)
        assert "DATA STOPPED" in shown["status"]
        assert received, "the independent subscriber received no warning"
        last = received[-1]
        expected = {v.vehicle_class: [int(v.level), LEVEL_NAMES[v.level]] for v in last.vehicles}
        assert shown["levels"] == expected
