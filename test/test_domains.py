"""The ROS domain of a test run (``ros_helpers/domains.py``, used by ``conftest.py``): two
concurrent runs never claim the same id, not when one of them was given its id by hand, and not
when their TMPDIRs differ.  Each case holds a lock in another process (a second test run) and
tries to claim the same id here."""

import os
import subprocess
import sys
import textwrap

import pytest

from ros_helpers import domains

HERE = os.path.dirname(os.path.abspath(__file__))

HOLDER = textwrap.dedent("""
    import os, sys
    sys.path.insert(0, {here!r})
    from ros_helpers import domains
    if sys.argv[1] == "claim":
        print(domains.claim(), flush=True)
    else:
        print(sys.argv[2] if domains.hold(sys.argv[2]) else "refused", flush=True)
    sys.stdin.read()        # hold the lock until the test closes our stdin
""").format(here=HERE)


class Holder:
    """Another process that claims an id, or holds one given by hand, until closed."""

    def __init__(self, *args, env=None):
        self.proc = subprocess.Popen([sys.executable, "-c", HOLDER, *args], env=env,
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        self.domain = self.proc.stdout.readline().strip()
        assert self.domain, "the holder process said nothing"

    def close(self):
        self.proc.stdin.close()
        self.proc.wait(timeout=30)


def test_an_id_another_run_claimed_is_not_claimed_again_even_with_another_tmpdir(tmp_path):
    env = dict(os.environ, TMPDIR=str(tmp_path))   # a clone or CI job with its own TMPDIR
    env.pop("CW_ROS_DOMAIN_LOCK_DIR", None)
    other = Holder("claim", env=env)
    try:
        with pytest.raises(RuntimeError, match="no free ROS_DOMAIN_ID"):
            domains.claim(ids=[int(other.domain)])
    finally:
        other.close()


def test_an_id_another_run_was_given_by_hand_is_not_claimed():
    # an id nobody holds at this moment: claim it in a throw-away process, then hand it over
    probe = Holder("claim")
    free = probe.domain
    probe.close()
    by_hand = Holder("hold", free)
    try:
        with pytest.raises(RuntimeError, match="no free ROS_DOMAIN_ID"):
            domains.claim(ids=[int(free)])
        # two runs given the same id by hand share it (their users' choice)
        second = Holder("hold", free)
        assert second.domain == free
        second.close()
    finally:
        by_hand.close()


def test_a_claim_skips_held_ids_and_an_id_by_hand_that_a_run_claimed_is_reported(capfd):
    other = Holder("claim")
    try:
        taken = int(other.domain)
        assert domains.hold(taken) is False
        assert f"ROS_DOMAIN_ID={taken} (set by hand) is in use" in capfd.readouterr().err
    finally:
        other.close()


def test_the_lock_folder_does_not_follow_tmpdir(monkeypatch, tmp_path):
    monkeypatch.delenv("CW_ROS_DOMAIN_LOCK_DIR", raising=False)
    monkeypatch.setenv("TMPDIR", str(tmp_path))
    assert domains.lock_dir() == "/tmp"
    monkeypatch.setenv("CW_ROS_DOMAIN_LOCK_DIR", str(tmp_path))
    assert domains.lock_dir() == str(tmp_path)
