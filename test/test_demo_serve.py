"""``make demo`` with ``DEMO_SERVE=1`` (``scripts/demo.sh``): the page's address, then serving
until interrupted.

A 15-min storm synthesised for the demo site's two anemometers is replayed at rate 400 (the
shipped two-hour storm took 40-100 s here, and serving is what is tested, not a storm's
decisions, which ``test_live_equals_batch`` checks), on a free port; the test reads the address
the script prints, waits for the line saying the replay ended, checks that the page
still serves the storm's last state, interrupts the script like Ctrl-C and sees it stop with
status 0 and the page gone.
"""

import json
import os
import pathlib
import re
import signal
import socket
import subprocess
import sys
import threading
import time
import urllib.error
import urllib.request

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.ros
def test_demo_serve_prints_the_address_and_serves_until_interrupted(tmp_path, ros_workspace):
    port = _free_port()
    bag = tmp_path / "storm"
    subprocess.run([sys.executable, "-m", "cw_ros.commands", "bags", "synth-storm", str(bag),
                    "--duration", "900", "--seed", "3",
                    "--anemometer", "pier4_mast:/demo_viaduct/wind/pier4_mast:0:0:10",
                    "--anemometer", "abutment_west:/demo_viaduct/wind/abutment_west:-300:0:6"],
                   check=True, capture_output=True, cwd=ROOT)
    env = dict(os.environ, DEMO_SERVE="1", DEMO_RATE="400", DEMO_PORT=str(port),
               DEMO_OUT=str(tmp_path / "demo"), DEMO_BAG=str(bag))
    proc = subprocess.Popen(["bash", str(ROOT / "scripts" / "demo.sh")], cwd=ROOT, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            start_new_session=True)
    lines = []
    reader = threading.Thread(target=lambda: lines.extend(proc.stdout), daemon=True)
    reader.start()

    def wait_for(pattern, timeout):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            for line in list(lines):
                found = re.search(pattern, line)
                if found:
                    return found
            if proc.poll() is not None:
                break
            time.sleep(0.2)
        raise AssertionError(f"no {pattern!r} in the demo's output:\n{''.join(lines)}")

    try:
        url = wait_for(r"operator page: (http://\S+)", 120).group(1)
        assert url == f"http://127.0.0.1:{port}/"
        wait_for(r"press Ctrl-C to stop", 300)
        with urllib.request.urlopen(url + "state.json", timeout=30) as r:
            view = json.load(r)
        assert view["site_id"] == "demo_viaduct"
        assert len(view["classes"]) == 6 and view["history"]["levels"]
        time.sleep(1.0)   # still serving a moment later (no wall-clock assertion on speed)
        assert proc.poll() is None
        os.killpg(proc.pid, signal.SIGINT)           # Ctrl-C reaches the whole group
        assert proc.wait(60) == 0
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    reader.join(10)
    assert "demo: stopping" in "".join(lines)
    with pytest.raises(urllib.error.URLError):
        urllib.request.urlopen(url + "state.json", timeout=5)
