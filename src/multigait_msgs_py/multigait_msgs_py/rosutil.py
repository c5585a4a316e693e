"""Filling a component's settings from ROS parameters, in one place for every node."""

from __future__ import annotations


def declare_params(node, defaults: dict) -> dict:
    """Declare each ROS parameter with its default and return the values, typed like the defaults.

    Parameters are declared with dynamic typing so that ``-p rate:=1000`` (an int) is
    accepted where the default is a float; a value that cannot be converted raises
    ValueError naming the parameter.
    """
    from rcl_interfaces.msg import ParameterDescriptor

    out = {}
    for name, default in defaults.items():
        value = node.declare_parameter(name, default, ParameterDescriptor(dynamic_typing=True)).value
        try:
            if isinstance(default, bool):
                out[name] = value if isinstance(value, bool) else str(value).lower() in ("1", "true", "yes")
            else:
                out[name] = type(default)(value)
        except (TypeError, ValueError):
            raise ValueError(f"parameter {name!r}: cannot use {value!r} as {type(default).__name__}") from None
    return out


def require(params: dict, positive: tuple[str, ...] = (), non_negative: tuple[str, ...] = ()) -> None:
    """ValueError naming the first parameter that is not a finite number > 0 (``positive``)
    or >= 0 (``non_negative``); run_node turns it into one fatal line and exit status 2."""
    import math

    for names, ok, what in ((positive, lambda v: v > 0, "> 0"), (non_negative, lambda v: v >= 0, ">= 0")):
        for name in names:
            v = params[name]
            if not (math.isfinite(v) and ok(v)):
                raise ValueError(f"parameter {name!r} must be a finite number {what}, got {v!r}")


def to_stamp(t: float):
    """Seconds of sim time -> builtin_interfaces/Time, exact to the nanosecond."""
    from builtin_interfaces.msg import Time

    ns = int(round(t * 1e9))
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def stamp_to_sec(stamp) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


class ImuByStamp:
    """The last ``keep`` /imu messages by stamp, to pair a /joint_states with the /imu of its
    instant: the two arrive on two subscriptions in either order."""

    def __init__(self, keep: int = 32):
        self.keep = keep
        self.by_stamp: dict[int, object] = {}

    def add(self, msg) -> None:
        s = msg.header.stamp
        self.by_stamp[s.sec * 1_000_000_000 + s.nanosec] = msg
        while len(self.by_stamp) > self.keep:
            self.by_stamp.pop(next(iter(self.by_stamp)))

    def for_state(self, js, exact: bool, within: float):
        """The /imu stamped like ``js``; unless ``exact`` (sim time), else the newest one within
        ``within`` s of it (a real driver's wall stamps); None while there is none."""
        s = js.header.stamp
        imu = self.by_stamp.get(s.sec * 1_000_000_000 + s.nanosec)
        if imu is None and not exact and self.by_stamp:
            newest = self.by_stamp[next(reversed(self.by_stamp))]
            if abs(stamp_to_sec(newest.header.stamp) - stamp_to_sec(s)) <= within:
                imu = newest
        return imu


def diagnostic(stamp_s: float, name: str, level: int, message: str, values: dict):
    """A DiagnosticArray with one status (level 0 OK, 1 WARN, 2 ERROR, 3 STALE)."""
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

    arr = DiagnosticArray()
    arr.header.stamp = to_stamp(stamp_s)
    st = DiagnosticStatus(level=bytes([level]), name=name, message=message, hardware_id=name)
    st.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
    arr.status = [st]
    return arr


def _shut_down_within(rclpy, seconds: float) -> bool:
    """True once the default context is shut down, waiting at most ``seconds`` for it."""
    import time

    deadline = time.monotonic() + seconds
    while rclpy.ok():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.01)
    return True


#: Wall seconds a stopping node's teardown (destroying the node, shutting rclpy down) may take
#: before the process exits anyway, with its threads' stacks on stderr.
TEARDOWN_LIMIT_S = 10.0


def _exit_if_stuck(seconds: float):
    """Start a daemon timer that ends the process (status 1) after ``seconds`` unless cancelled.

    A selector node once did not exit within 30 s of SIGINT in a test, with nothing on its
    log; a node that does not stop must not hold up a stack's shutdown, and its stacks say where.
    """
    import faulthandler
    import os
    import sys
    import threading

    def stuck():
        print(f"teardown did not finish within {seconds:g} s; exiting. Threads:", file=sys.stderr, flush=True)
        faulthandler.dump_traceback(all_threads=True)
        os._exit(1)

    timer = threading.Timer(seconds, stuck)
    timer.daemon = True
    timer.start()
    return timer


def run_node(name: str, make_shell, params: dict) -> int:
    """Init rclpy, build the node's shell from its parameters, spin, and shut down cleanly.

    A ValueError or FileNotFoundError from the shell's constructor (bad parameter, missing
    or incompatible file) is logged as fatal and gives exit status 2. SIGUSR1 prints every
    thread's stack to stderr (a hung node, on request); a teardown that takes more than
    TEARDOWN_LIMIT_S ends the process with status 1 and those stacks.
    """
    import faulthandler
    import signal

    import rclpy
    from rclpy.executors import ExternalShutdownException

    faulthandler.register(signal.SIGUSR1, all_threads=True)
    rclpy.init()
    node = rclpy.create_node(name)
    shell = None
    try:
        try:
            shell = make_shell(node, declare_params(node, params))
        except (ValueError, FileNotFoundError) as exc:
            node.get_logger().fatal(str(exc))
            return 2
        if hasattr(shell, "start"):
            shell.start()
        # rclpy.spin with a bounded wait, which returns to Python four times a second. Twice in
        # clean-clone runs a node sat in rclpy.spin's unbounded wait for 30 s after SIGINT
        # (faulthandler's stack: executors.py _wait_for_ready_callbacks, no other Python thread);
        # back in Python, the chained KeyboardInterrupt or the shut-down context ends the loop.
        executor = rclpy.get_global_executor()
        try:
            executor.add_node(node)
            while executor.context.ok():
                executor.spin_once(timeout_sec=0.25)
        finally:
            executor.remove_node(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception as exc:
        # rclpy shuts the context down on SIGINT/SIGTERM from its own thread, after the signal:
        # an entity used in that window fails (once seen: pybind11's "Unable to convert call
        # argument '0' to Python object") while rclpy.ok() is still true. So wait a moment for
        # the shutdown before calling it an error.
        if not _shut_down_within(rclpy, 1.0):
            raise
        node.get_logger().info(f"stopped by a signal during a callback ({type(exc).__name__}: {exc})")
    finally:
        watchdog = _exit_if_stuck(TEARDOWN_LIMIT_S)
        if shell is not None and hasattr(shell, "stop"):
            shell.stop()
        node.destroy_node()
        rclpy.try_shutdown()
        watchdog.cancel()
    return 0


class SpinningNode:
    """An rclpy node of this process spun by a background thread (demo, evaluation, tests).

    Inits rclpy's default context if needed (ROS_DOMAIN_ID is read then); callbacks run
    on the spinning thread, so what they store must be read under the caller's own care
    (appends to lists are atomic in CPython). ``close()`` stops the thread and destroys
    the node; the context stays for the next one. Usable as a context manager.
    """

    def __init__(self, name: str):
        import threading

        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        if not rclpy.ok():
            rclpy.init()
        self.node = rclpy.create_node(name)
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, name=f"spin_{name}", daemon=True)
        self._started = False

    def start(self) -> SpinningNode:
        """Start spinning (after the subscriptions are made)."""
        if not self._started:
            self._started = True
            self._thread.start()
        return self

    def _spin(self) -> None:
        while not self._stop.is_set():
            self.executor.spin_once(timeout_sec=0.05)

    def close(self) -> None:
        self._stop.set()
        if self._started:
            self._thread.join(timeout=2)
        self.executor.remove_node(self.node)
        self.node.destroy_node()

    def __enter__(self) -> SpinningNode:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.close()
