"""ROS wiring shared by the nodes: parameters with descriptors, QoS profiles, conversions.

Everything here is adapter code; the decisions live in ``cw_ros.warning`` and
``cw_ros.wind.statistics``.
"""

import contextlib
import gc
import os
import pathlib
import signal
import sys
import threading
import traceback

import rclpy
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy,
                       qos_profile_sensor_data)
from rclpy.signals import SignalHandlerOptions

from cw_ros.messages import stamp_fields, statistics_fields, warning_fields
from cw_ros.nodes.safety_timers import catch_up

#: Anemometer streams: best effort (sensor data), volatile; keep the last 1000 so that a burst
#: (20 anemometers at 20 Hz for 2.5 s, or a replay at high rate) waits instead of being lost.
SENSOR_QOS = QoSProfile(depth=1000, history=HistoryPolicy.KEEP_LAST,
                        reliability=qos_profile_sensor_data.reliability,
                        durability=qos_profile_sensor_data.durability)
#: Statistics: reliable, a few periods of every anemometer.
STATISTICS_QOS = QoSProfile(depth=200, history=HistoryPolicy.KEEP_LAST,
                            reliability=ReliabilityPolicy.RELIABLE,
                            durability=DurabilityPolicy.VOLATILE)
#: The warning is state, not a stream: a sign controller that starts late gets it at once.
WARNING_QOS = QoSProfile(depth=1, history=HistoryPolicy.KEEP_LAST,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: Road condition commands: latched too, so the last command survives a node restart.
CONDITION_QOS = WARNING_QOS
#: Surface announcements (surface_generator -> wind_warning): reliable and latched, the last
#: few (one per class of a run), so a wind_warning that starts late still hears of them.
SURFACE_UPDATE_QOS = QoSProfile(depth=10, history=HistoryPolicy.KEEP_LAST,
                                reliability=ReliabilityPolicy.RELIABLE,
                                durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: Build progress: a stream, reliable, the last few.
PROGRESS_QOS = QoSProfile(depth=10, history=HistoryPolicy.KEEP_LAST,
                          reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.VOLATILE)



def declare(node, name, default, description, *, low=None, high=None, step=None,
            read_only=True):
    """Declare a parameter with a descriptor (and a range for numbers); return its value.

    rclpy enforces the type (fixed by the default) and the range; a value from a parameter
    file or ``-p`` that breaks either becomes a :class:`StartupError` naming the parameter.
    On a lifecycle node (``cw_ros.nodes.lifecycle.ManagedNode``) the error is recorded
    instead and fails ``configure``; the parameter is then writable while unconfigured.
    """
    descriptor = ParameterDescriptor(description=description, read_only=read_only)
    if isinstance(default, float) and low is not None:
        descriptor.floating_point_range = [FloatingPointRange(
            from_value=float(low), to_value=float(high), step=float(step or 0.0))]
    elif isinstance(default, int) and not isinstance(default, bool) and low is not None:
        descriptor.integer_range = [IntegerRange(
            from_value=int(low), to_value=int(high), step=int(step or 0))]
    limits = f" in [{low}, {high}]" if low is not None else ""
    message = (f"{node.get_name()}: parameter {name}: expected a {type(default).__name__}"
               f"{limits} ({description})")
    if hasattr(node, "declare_managed"):  # a lifecycle node: a bad value fails configure only
        return node.declare_managed(name, default, descriptor, message)
    try:
        return node.declare_parameter(name, default, descriptor).value
    except (InvalidParameterTypeException, InvalidParameterValueException) as exc:
        raise StartupError(f"{message}; {exc}") from None


def share_directory():
    """``share/cw_ros`` of the installed package, or the source tree when run from it."""
    try:
        from ament_index_python.packages import PackageNotFoundError, get_package_share_directory
        try:
            return pathlib.Path(get_package_share_directory("cw_ros"))
        except PackageNotFoundError:
            pass
    except ImportError:
        pass
    return pathlib.Path(__file__).resolve().parents[2]


def resolve_config_path(path):
    """Resolve a file named in a parameter: as given if it exists, else under share/cw_ros.

    So ``config/sites/demo_viaduct.yaml`` works from the repository root and from anywhere
    once the workspace is sourced.
    """
    given = pathlib.Path(os.path.expanduser(path))
    if given.is_absolute() or given.exists():
        return str(given)
    shared = share_directory() / given
    return str(shared if shared.exists() else given)


def seconds_to_stamp(stamp, seconds):
    """Set a ``builtin_interfaces/Time`` from float seconds; return it."""
    fields = stamp_fields(seconds)
    stamp.sec, stamp.nanosec = fields["sec"], fields["nanosec"]
    return stamp


def clock_seconds(node):
    """The node clock (sim time under ``use_sim_time``) in float seconds."""
    return node.get_clock().now().nanoseconds * 1e-9


def statistics_message(site_id, anemometer_id, snapshot, time):
    """A ``cw_msgs/WindStatistics`` of a snapshot that refers to ``time``."""
    from cw_msgs.msg import WindStatistics
    return fill_rclpy(WindStatistics(), statistics_fields(site_id, anemometer_id, snapshot, time))


def warning_message(site_id, decision, time):
    """A ``cw_msgs/WindWarning`` of an engine decision at ``time``."""
    from cw_msgs.msg import WindWarning
    return fill_rclpy(WindWarning(), warning_fields(site_id, decision, time))


def fill_rclpy(msg, values):
    """Set an rclpy message's fields from a nested dict (sequences of messages included)."""
    types = msg.get_fields_and_field_types()
    for name, value in values.items():
        if isinstance(value, dict):
            fill_rclpy(getattr(msg, name), value)
        elif isinstance(value, list) and "/" in types[name]:
            element = type(msg).SLOT_TYPES[list(types).index(name)].value_type
            module = __import__(".".join(element.namespaces), fromlist=[element.name])
            cls = getattr(module, element.name)
            setattr(msg, name, [fill_rclpy(cls(), v) for v in value])
        else:
            setattr(msg, name, value)
    return msg


def init_rclpy(args=None):
    """``rclpy.init`` for a cw_ros process: rclpy installs no signal handler of its own.

    SIGINT and SIGTERM are the process's to handle, with :func:`stop_signals`.
    """
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)


@contextlib.contextmanager
def stop_signals(on_stop=None):
    """SIGINT and SIGTERM set the flag this yields (and call ``on_stop``) instead of raising.

    Python's own SIGINT handler raises ``KeyboardInterrupt`` at whatever the main thread runs
    at that moment: a callback halfway through an update, or rclpy's ``take_message``, where
    pybind11 reports it as ``RuntimeError: Unable to convert call argument '0' to Python
    object``.  Under a flood of samples, 11 of 12 Ctrl-Cs of ``bringup`` ended that way, as a
    FATAL error with status 1 (seen first when two test runs shared a DDS domain).  rclpy's
    own handlers (SIGINT and SIGTERM, what ``ros2 launch`` sends after SIGINT and what a
    service manager sends) shut the context down under the running code: ``replay`` then died
    with a traceback at its next publish.  With the flag, the loop finishes the callback it is
    in, sees the flag and returns, and the process shuts down cleanly.  A second signal
    raises ``KeyboardInterrupt`` as before, so a process that hangs can still be interrupted.
    The previous handlers come back on exit.  Outside the main thread (where Python allows no
    handler) nothing is installed.
    """
    stop = threading.Event()
    if threading.current_thread() is not threading.main_thread():
        yield stop
        return

    def handler(signum, frame):
        if stop.is_set():
            raise KeyboardInterrupt
        stop.set()
        if on_stop is not None:
            on_stop()

    previous = {sig: signal.signal(sig, handler) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield stop
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)


def spin_until_stopped(executor, stop, period=0.5, nodes=()):
    """Spin ``executor`` until ``stop`` is set or the context shuts down.

    ``spin_once`` with a timeout, so that a stop request is seen within ``period`` seconds even
    when nothing arrives (rclpy's ``EventsExecutor.spin()`` never dispatches either, 9.1.2).
    Between events, the overdue runs of ``nodes``' safety timers are made
    (:mod:`cw_ros.nodes.safety_timers`: a flood of messages cannot hold the heartbeat back);
    pass ``nodes`` only when they all run on real time.
    """
    while rclpy.ok() and not stop.is_set():
        executor.spin_once(timeout_sec=period)
        if nodes:
            catch_up(nodes)


def spin_node(factory, args=None, events=False):
    """``main()`` body of a node: init, build, spin, clean shutdown; return an exit status."""
    return spin_nodes([factory], args, events)


def spin_nodes(factories, args=None, events=False):
    """Init rclpy with ``args``, build the nodes in order, spin them on one executor.

    One single-threaded executor: rclpy's multi-threaded one was measured to fall behind at a
    few hundred samples per second (its dispatch overhead).  With ``events`` (the live chain:
    ``wind_stats``, ``wind_warning``, ``bringup``) and real time, that executor is rclpy's
    ``EventsExecutor`` (:func:`make_executor`).  A configuration error raised while
    building a node (bad site file, bad surface file, bad parameter) stops the process with the
    message and status 2; the nodes already built are destroyed cleanly.  A lifecycle node
    (``cw_ros.nodes.lifecycle``) is started once built, in order: with ``autostart`` it is
    configured and activated (a bad file leaves it unconfigured, the process keeps serving its
    lifecycle services; with ``exit_on_error`` it stops as above).  SIGINT and SIGTERM stop
    the spin between callbacks (:func:`stop_signals`): status 0.
    """
    init_rclpy(args)
    nodes = []
    with stop_signals() as stop:
        phase = "while starting"
        try:
            for factory in factories:
                nodes.append(factory())
                if hasattr(nodes[-1], "start"):
                    nodes[-1].start()
            executor = make_executor(nodes, events)
            for node in nodes:
                executor.add_node(node)
            # What exists now stays for the process's life (modules, the site, the statistics'
            # windows): frozen, the cyclic collector never walks it again, so a full collection
            # while a warning waits costs about 25 ms instead of 100 ms with 20 full 10-min windows
            # (bench/bench_gc.py, on the 2-core development machine under load).  Cyclic garbage
            # among these objects would never be freed: only a node reconfigured at run time drops
            # any, once.
            gc.freeze()
            if events and nodes:
                nodes[0].get_logger().info(f"executor: {type(executor).__name__}")
            phase = "while running"
            spin_until_stopped(executor, stop, nodes=() if on_sim_time(nodes) else nodes)
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        except StartupError as exc:
            print(f"[FATAL] {short_message(exc)}", file=sys.stderr, flush=True)
            return 2
        except Exception as exc:  # a bug, not a bad file: say what it was, then shut down cleanly
            traceback.print_exc(limit=8)
            print(f"[FATAL] unexpected error {phase}: {type(exc).__name__}: "
                  f"{short_message(exc)}", file=sys.stderr, flush=True)
            return 1
        finally:
            for node in nodes:
                node.destroy_node()
            rclpy.try_shutdown()
        return 0


def make_executor(nodes, events=True):
    """The executor of a process: rclpy's ``EventsExecutor`` for the live chain, else single.

    rclpy's ``SingleThreadedExecutor`` rebuilds its wait set in Python on every wake-up (every
    subscription, timer, service and event handler of the process: in ``bringup`` 22
    subscriptions, 3 timers, 24 services and 76 QoS event handlers) and wraps every message in
    a task; at 1000 samples/s that was about 2/3 of the chain's CPU (py-spy during
    ``bench/bench_nodes.py``).  The ``EventsExecutor`` (``rclpy.experimental``, C++) is driven
    by the middleware's per-message events instead.  It is taken only where it was checked to
    decide as before: with ``events``, all nodes on real time (under ``use_sim_time`` it failed
    ``test_nodes.py``'s storm test, not investigated further, so replays keep the
    single-threaded executor), unless the environment says ``CW_ROS_EXECUTOR=single``.  It
    ignores callback groups; these nodes use the default group on one thread anyway.
    """
    single = os.environ.get("CW_ROS_EXECUTOR", "events") == "single"
    if events and not single and not on_sim_time(nodes):
        from rclpy.experimental import EventsExecutor
        return EventsExecutor()
    return SingleThreadedExecutor()


def on_sim_time(nodes):
    """Whether any of ``nodes`` runs on simulated time (``use_sim_time``)."""
    return any(n.get_parameter("use_sim_time").value for n in nodes)


def short_message(exc, limit=2000):
    """``str(exc)`` cut to ``limit`` characters (a message never embeds a huge value whole)."""
    text = str(exc)
    return text if len(text) <= limit else f"{text[:limit]}... ({len(text)} chars)"


class StartupError(Exception):
    """A node cannot start: bad site file, surface file or parameter (message says which)."""
