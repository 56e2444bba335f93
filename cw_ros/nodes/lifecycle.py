"""Managed (lifecycle) nodes: the plumbing ``wind_stats`` and ``wind_warning`` share.

A :class:`ManagedNode` is an ``rclpy.lifecycle.LifecycleNode`` (ROS 2 managed nodes: states
unconfigured, inactive, active, finalized; the standard services ``~/change_state``,
``~/get_state``, ``~/get_available_states``, ``~/get_available_transitions``,
``~/get_transition_graph`` and the topic ``~/transition_event``, which is what ``ros2
lifecycle`` uses).  A node file only says what each step does:

``configure()``
    read the parameters (:func:`cw_ros.nodes.common.declare`), load and validate the site
    file and surfaces, create the publishers (``create_lifecycle_publisher``: they publish only
    while active).  A :class:`~cw_ros.nodes.common.StartupError` (bad file, bad parameter)
    makes the transition FAIL: whatever ``configure`` had created is destroyed, the node is
    back in *unconfigured*, alive, with the reason logged and kept in :attr:`last_error`.
    Configuring again re-reads the parameters and the files, so a fixed file (or a parameter
    set with the standard ``~/set_parameters`` service) brings it up without a restart.
``activate()``
    create the subscriptions and timers: the topics go live.
``deactivate``
    the subscriptions and timers created by ``activate`` are destroyed (the base does it;
    ``deactivate()`` is a hook for more), the lifecycle publishers stop publishing.  What was
    loaded stays, so activating again resumes with the same state.
``cleanup()``
    a hook to release what ``configure`` loaded (an open audit log); the base then destroys
    the publishers ``configure`` created.  Also called after a failed ``configure``, so it must
    cope with a half-configured node.

The base finds what each step created by comparing the node's publishers, subscriptions,
timers, clients and services before and after it, so node files keep calling the usual
``create_*`` methods.  Every transition is logged with its outcome.

Parameters are declared in the first ``configure`` and are writable (``~/set_parameters``)
only while the node is unconfigured: they are read in ``configure``, so a value set later
would silently not apply; changing one means deactivate, clean up, set, configure, activate.
A value from a parameter file or ``-p`` of the wrong type or out of range does not stop the
node: the parameter is declared with its default, the error is recorded and ``configure``
fails naming it until a valid value is set.  (So with ``autostart:=false`` the node's own
parameters are listed only after its first configure; give them in the parameter file or with
``-p``, or set them after a first, failed configure.)

Two parameters of the base itself (read-only, read in the constructor):

``autostart`` (default true)
    :meth:`start` (called by ``spin_nodes`` once the node is built) configures and activates;
    false: the node waits in unconfigured for an external lifecycle manager.
``exit_on_error`` (default false)
    with ``autostart``, a failed configure stops the process with ``[FATAL] <reason>`` and
    exit status 2, as before lifecycle nodes, for scripts.

A programming error (an exception other than ``StartupError``) in a transition is logged with
its traceback and the transition returns ERROR (rclpy then runs ``on_error``, which returns
the node to unconfigured); during :meth:`start` it ends the process with status 1 instead,
since no manager is there to see it.
"""

import traceback

from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.lifecycle import LifecycleNode, TransitionCallbackReturn
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult

from cw_ros.nodes.common import StartupError, short_message

SUCCESS = TransitionCallbackReturn.SUCCESS
FAILURE = TransitionCallbackReturn.FAILURE
ERROR = TransitionCallbackReturn.ERROR

#: States in which the parameters read by ``configure`` may be changed.
_WRITABLE_STATES = ("unconfigured", "configuring")


class ManagedNode(LifecycleNode):
    """A lifecycle node whose steps are the hooks below (see the module docstring).

    Hooks: ``configure``, ``activate``, ``deactivate``, ``cleanup``.
    """

    def __init__(self, name, **kwargs):
        super().__init__(name, **kwargs)
        #: names of the parameters ``configure`` declared (writable while unconfigured)
        self.managed_parameters = set()
        #: parameter name -> why the value given for it was refused (cleared when set validly)
        self.parameter_errors = {}
        #: reason of the last failed transition ("" after a successful configure)
        self.last_error = ""
        #: the exception of a programming error in the last transition (None otherwise)
        self.unexpected_error = None
        self._created = {"configure": [], "activate": []}
        self.autostart = self._own_parameter(
            "autostart", True, "Configure and activate at start; false: wait in unconfigured "
            "for a lifecycle manager (~/change_state).")
        self.exit_on_error = self._own_parameter(
            "exit_on_error", False, "With autostart: a failed configure (bad site file, surface "
            "or parameter) stops the process with [FATAL] and exit status 2 instead of leaving "
            "the node unconfigured.")
        self.add_on_set_parameters_callback(self._guard_parameters)
        self.add_post_set_parameters_callback(self._parameters_set)

    # -- hooks for the node files --------------------------------------------------------

    def configure(self):
        """Read parameters, load files, create publishers; raise StartupError when unusable."""

    def activate(self):
        """Create subscriptions and timers."""

    def deactivate(self):
        """Undo what ``activate`` did beyond its subscriptions and timers (destroyed anyway)."""

    def cleanup(self):
        """Release what ``configure`` loaded (may run on a half-configured node)."""

    # -- parameters ------------------------------------------------------------------------

    def declare_managed(self, name, default, descriptor, message):
        """Declare a parameter read by ``configure``; return its value (see ``declare``).

        The first configure declares it (with the override from a parameter file or ``-p``
        when that is valid; else with ``default``, recording ``message`` as the error); a later
        configure returns the current value (possibly set through ``~/set_parameters``).
        """
        if self.has_parameter(name):
            return self.get_parameter(name).value
        descriptor.read_only = False    # writable while unconfigured (_guard_parameters)
        self.managed_parameters.add(name)
        try:
            return self.declare_parameter(name, default, descriptor).value
        except (InvalidParameterTypeException, InvalidParameterValueException) as exc:
            value = self.declare_parameter(name, default, descriptor, ignore_override=True).value
            self.parameter_errors[name] = f"{message}; {exc}"
            return value

    def require_valid_parameters(self):
        """Raise StartupError naming every parameter whose given value was refused."""
        if self.parameter_errors:
            raise StartupError("; ".join(self.parameter_errors[name]
                                         for name in sorted(self.parameter_errors)))

    def _own_parameter(self, name, default, description):
        try:
            return self.declare_parameter(name, default, ParameterDescriptor(
                description=description, read_only=True)).value
        except (InvalidParameterTypeException, InvalidParameterValueException) as exc:
            raise StartupError(f"{self.get_name()}: parameter {name}: expected a "
                               f"{type(default).__name__} ({description}); {exc}") from None

    def _guard_parameters(self, parameters):
        state = self.state_label()
        for parameter in parameters:
            if parameter.name in self.managed_parameters and state not in _WRITABLE_STATES:
                return SetParametersResult(successful=False, reason=(
                    f"{self.get_name()}: parameter {parameter.name} is read when the node is "
                    f"configured; it is {state}: deactivate and clean up first"))
        return SetParametersResult(successful=True)

    def _parameters_set(self, parameters):
        for parameter in parameters:
            self.parameter_errors.pop(parameter.name, None)

    # -- state -------------------------------------------------------------------------------

    def state_label(self):
        """The current lifecycle state: ``unconfigured``, ``inactive``, ``active``, ..."""
        return self._state_machine.current_state[1]

    def start(self):
        """``autostart``: configure and activate now; otherwise wait for a manager.

        Raises StartupError when configuring failed and ``exit_on_error`` is set, and
        re-raises a programming error met while configuring or activating.
        """
        if not self.autostart:
            self.get_logger().info("autostart is false: unconfigured, waiting for a lifecycle "
                                   "manager (~/change_state)")
            return
        self.trigger_configure()
        if self.state_label() == "inactive":
            self.trigger_activate()
        if self.unexpected_error is not None:
            raise self.unexpected_error
        if self.exit_on_error and self.state_label() != "active":
            raise StartupError(self.last_error)

    # -- transitions -----------------------------------------------------------------------

    def on_configure(self, state):
        """Configuring: ``configure``; on failure nothing it created stays."""
        self.unexpected_error = None
        result = self._step("configure", state, lambda: self._configure_all(state))
        if result == SUCCESS:
            self.last_error = ""
        else:  # nothing of a failed configure stays: the next try starts from scratch
            self._release("configure")
            self._run_cleanup_hook()
        return result

    def on_activate(self, state):
        """Activating: the publishers on, then ``activate``."""
        result = self._step("activate", state, lambda: self._activate_all(state))
        if result != SUCCESS:   # back to inactive: nothing of the failed activation stays
            self._release("activate")
            super().on_deactivate(state)
        return result

    def on_deactivate(self, state):
        """Deactivating: ``deactivate``, what ``activate`` created destroyed, publishers off."""
        return self._step("deactivate", state, lambda: self._deactivate_all(state))

    def on_cleanup(self, state):
        """Cleaning up: ``cleanup``, then what ``configure`` created destroyed."""
        return self._step("cleanup", state, self._cleanup_all)

    def on_shutdown(self, state):
        """Shutting down: deactivate and clean up as far as needed."""
        def shutdown():
            if state.label == "active":
                self._deactivate_all(state)
            if state.label in ("active", "inactive"):
                self._cleanup_all()
        return self._step("shutdown", state, shutdown)

    def on_error(self, state):
        """After a programming error: release everything, back to unconfigured."""
        self._release("activate")
        self._release("configure")
        self._run_cleanup_hook()
        self.get_logger().error(f"lifecycle: error processing done, back to unconfigured "
                                f"(last error: {self.last_error})")
        return SUCCESS

    def _configure_all(self, state):
        self._tracked("configure", self.configure)
        self.require_valid_parameters()   # in case configure did not check them itself
        return super().on_configure(state)

    def _activate_all(self, state):
        result = super().on_activate(state)  # enables the lifecycle publishers
        self._tracked("activate", self.activate)
        return result

    def _deactivate_all(self, state):
        self.deactivate()
        self._release("activate")
        return super().on_deactivate(state)  # disables the lifecycle publishers

    def _cleanup_all(self):
        self.cleanup()
        self._release("configure")
        return SUCCESS

    def _run_cleanup_hook(self):
        try:
            self.cleanup()
        except Exception:  # noqa: BLE001 - already failing; say so and go on releasing
            self.get_logger().error(f"lifecycle: cleanup after a failed configure raised:\n"
                                    f"{traceback.format_exc(limit=8)}")

    def _step(self, name, state, body):
        """Run one transition's body; log it and its outcome; map errors to return codes."""
        try:
            result = body()
        except StartupError as exc:
            self.last_error = short_message(exc)
            self.get_logger().error(f"lifecycle: {name} failed, staying {state.label}: "
                                    f"{self.last_error}")
            return FAILURE
        except Exception as exc:  # a bug, not a bad file: log it whole
            self.unexpected_error = exc
            self.last_error = f"unexpected error: {type(exc).__name__}: {short_message(exc)}"
            self.get_logger().error(f"lifecycle: {name} raised {type(exc).__name__}:\n"
                                    f"{traceback.format_exc(limit=8)}")
            return ERROR
        if result == SUCCESS:
            goal = {"configure": "inactive", "activate": "active", "deactivate": "inactive",
                    "cleanup": "unconfigured", "shutdown": "finalized"}[name]
            self.get_logger().info(f"lifecycle: {name}: {state.label} -> {goal}")
        else:
            self.get_logger().error(f"lifecycle: {name} returned {result}, staying "
                                    f"{state.label}")
        return result

    # -- what each step created ----------------------------------------------------------

    def _entities(self):
        return [*self.publishers, *self.subscriptions, *self.timers, *self.clients,
                *self.services]

    def _tracked(self, phase, body):
        before = {id(e) for e in self._entities()}
        try:
            body()
        finally:  # a failing step's partial entities are released by its caller
            self._created[phase].extend(e for e in self._entities() if id(e) not in before)

    def _release(self, phase):
        """Destroy what ``phase`` created, newest first."""
        created, self._created[phase] = self._created[phase], []
        for entity in reversed(created):
            if entity in self._managed_entities:
                self.destroy_lifecycle_publisher(entity)
            elif entity in list(self.publishers):
                self.destroy_publisher(entity)
            elif entity in list(self.subscriptions):
                self.destroy_subscription(entity)
            elif entity in list(self.timers):
                self.destroy_timer(entity)
            elif entity in list(self.clients):
                self.destroy_client(entity)
            elif entity in list(self.services):
                self.destroy_service(entity)
