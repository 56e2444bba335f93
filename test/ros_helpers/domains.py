"""A ROS_DOMAIN_ID per test process that no concurrent test run on this machine shares.

DDS discovery on loopback reaches every process of the machine in the same domain, so two
test runs in one domain hear each other's nodes (two ``make test`` in two clones, a developer's
run with ``ROS_DOMAIN_ID`` set beside a ``make test``).  Each run therefore holds a lock on
``cw_ros_ros_domain_<id>.lock`` for its lifetime, in one directory for the whole machine:

- a claimed id (``ROS_DOMAIN_ID`` unset, and every pytest-xdist worker) is locked exclusively;
  the first id in 1..101 (safe with Fast DDS's default port mapping) whose lock is free;
- an id set by hand is locked shared, so that several runs given the same id by their users
  may share it (their choice) but no run claims it beside them.

The kernel drops a lock when its process ends, so a killed run frees its id.  The directory is
``CW_ROS_DOMAIN_LOCK_DIR``, else ``/tmp`` -- not ``tempfile.gettempdir()``: a clone or CI job
with its own ``TMPDIR`` would look at other locks and claim an id in use.  A lock file another
user created (mode 0644 under the usual umask) is opened read-only, which ``flock`` accepts.

Not covered: processes a killed run leaves behind (its nodes) keep using the id after the
lock is gone, and programs that do not take these locks (a ``ros2`` shell in domain 5).
"""

import fcntl
import os
import random
import sys
import tempfile

IDS = range(1, 102)
_HELD = []   # open lock files: held until the process ends


def lock_dir():
    """The machine-wide folder of the domain locks."""
    folder = os.environ.get("CW_ROS_DOMAIN_LOCK_DIR")
    if folder:
        return folder
    return "/tmp" if os.path.isdir("/tmp") and os.access("/tmp", os.W_OK) \
        else tempfile.gettempdir()


def _open(domain, folder):
    path = os.path.join(folder, f"cw_ros_ros_domain_{domain}.lock")
    try:
        fd = os.open(path, os.O_CREAT | os.O_RDWR, 0o666)
    except PermissionError:      # another user's lock file: a read-only descriptor locks too
        return os.open(path, os.O_RDONLY)
    try:
        os.fchmod(fd, 0o666)     # so that other users can open it as well (if ours)
    except OSError:
        pass
    return fd


def claim(ids=IDS, folder=None, seed=None):
    """Lock a free id of ``ids`` exclusively for this process's lifetime; return it (str)."""
    folder = folder or lock_dir()
    order = list(ids)
    random.Random(os.getpid() if seed is None else seed).shuffle(order)
    for domain in order:
        fd = _open(domain, folder)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            continue
        _HELD.append(fd)
        return str(domain)
    raise RuntimeError(f"no free ROS_DOMAIN_ID among {len(order)} ids "
                       f"({min(order, default='-')}..{max(order, default='-')}): "
                       f"every lock in {folder} is held (that many concurrent test runs?)")


def hold(domain, folder=None):
    """Lock an id set by hand, shared, so that no run claims it; False if one already has.

    A value that is not an integer is left to the middleware to refuse.
    """
    try:
        number = int(domain)
    except (TypeError, ValueError):
        return True
    fd = _open(number, folder or lock_dir())
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except OSError:
        os.close(fd)
        print(f"conftest: ROS_DOMAIN_ID={number} (set by hand) is in use by another test "
              "run on this machine: their nodes may hear each other", file=sys.stderr)
        return False
    _HELD.append(fd)
    return True
