"""The ``sim`` node: a thin ROS shell around multigait_sim.core.Simulator.

Parameters (``--ros-args -p name:=value``):
    mode            realtime (paced to the wall clock) | lockstep (one control period per
                    received /joint_command; deterministic, as fast as the machine allows)
    terrain         flat | fractal | slope | gaps | discrete | course
    seed            RNG seed
    init_noise      rad: each reset starts every joint within this of the nominal pose, drawn
                    from the seed (default 0: the nominal pose; SimConfig.init_noise)
    joint_state_rate  /joint_states rate in Hz (default 200; must divide 1000; 1000 works).
                    The default is a measurement: an rclpy subscriber here pays about 0.5 ms
                    per message (55 % of a core at 1 kHz, SingleThreadedExecutor and raw
                    alike), and the policy node, the selector and a recorder each pay it; at
                    200 Hz the whole stack keeps real time on 2 cores.
    imu_rate        /imu rate in Hz (default 50; /imu is also sent at every control boundary)
    clock_rate      /clock rate in Hz (default 50; /clock is also sent at every control boundary)
    latency_ms, motor_strength, pd_factor, payload, friction: see SimConfig
    joint_damping, joint_frictionloss, joint_armature: passive joint dynamics
                    (multigait_sim.dynamics.JointDynamics; default the paper's: 0, 0, 0.01)
    lockstep_resend_s  in lock-step, re-publish the current state after this wall time
                    without a command (so late subscribers start)
    lockstep_wait_subscribers  in lock-step, hold at t = 0 until /joint_states has at
                    least this many subscriptions (the policy node plus, say, a recorder or
                    a test probe), so that none of them misses the start (default 0: no wait)
    max_lag_s       in real time, how far (s) the sim may fall behind the wall clock
                    before it drops the debt instead of catching up
    command_timeout real time only: once commands have come, no /joint_command for this many
                    seconds of sim time (default 0.06) puts the robot in the safe stance
                    (Simulator.enter_stance: targets ramp to a crouched pose with stiffer,
                    more damped PD gains), said on the log and /diagnostics; the next command
                    leaves it.
                    0.06 s is 3 control periods: holding a mid-stride target longer is what
                    topples a trotting robot (first recipe's trot at 0.6 m/s, 1.2 Hz, on the
                    core: 0 falls in 20 tries with 60 ms of hold, 2 in 20 with 100 ms, 4 in 10
                    with 250 ms). A scheduling stall that long costs only the first steps of the
                    stance's ramp before the next command. 0 disables it. Sim time, not wall
                    time: a stall of the sim's own process publishes no state for the policy to
                    answer, and must not read as a dead policy.
    max_command_delay_ms  real time only (default 20, one control period; 0: off): once a
                    control period's state has waited this long (sim ms) for its /joint_command,
                    hold the physics until
                    the command comes (at most PAUSE_LIMIT_S of wall time; after that the policy
                    is taken for dead and the stance timeout applies), so the robot never runs
                    on a target older than the policies were trained with (Table 2's latency,
                    up to 20 ms) because the machine is loaded; the real-time factor drops
                    instead. The wall time held is reported on /diagnostics (``paused_s``).
                    Measured (soak, 10 min beside a 2-process training): off, 2,501 of 27,080
                    periods went without a command, the stance came 323 times and the robot
                    fell 13 times; at 20 ms, 0 stances, 2 falls (a step the quiet machine also
                    fell at), 14 s held (real-time factor 0.95). Set 0 to test a controller's
                    real-time behaviour: a real robot does not wait.
    viewer          open the MuJoCo viewer (needs a display)
    height_map_rate /height_map rate in Hz (default 5; stamped, codec.HEIGHT_MAP_SEGMENTS)
    tf_rate         /tf rate in Hz (default 50, the control rate; must divide 1000; 0: no TF).
                    /tf carries odom -> base_link (ground truth) and the 12 joint frames,
                    /tf_static the four feet, once (multigait_sim.frames.FrameTree).
    robot_description  publish the URDF of the simulated model (multigait_sim.urdf, with
                    the joint dynamics in force) on /robot_description, once, latched

/joint_command carries PD targets in ``position`` and may carry joint torques in ``effort``
(N m): with targets, a feed-forward torque added to the PD law; with ``position`` empty, the
torque applied as it is, the PD off (how the convex MPC, multigait_control.nodes.mpc, drives
the sim). Both through Simulator.set_command: clipped at the torque limit, the latency applied.

Every state published at a control boundary (t = k * 20 ms) carries the exact sim
time in its header; /joint_states is published last so that a node triggered by it
finds /imu of the same instant already sent.

/diagnostics (multigait_sim), once a second of sim time: in real time it carries how late the
policy's commands came in that second (multigait_sim.timing: ``periods_missed``, control
periods without a new /joint_command; ``commands_late``, commands applied more than one
period after the state they answer; ``command_delay_ms_max`` and ``_mean``; totals since the
start) and is a warning when a period was missed.
"""

from __future__ import annotations

import threading
import time

import numpy as np

from multigait_msgs_py import robot, topics
from multigait_msgs_py.codec import height_map_msg, labelled_msg
from multigait_msgs_py.rosutil import diagnostic, require, run_node, stamp_to_sec
from multigait_msgs_py.rosutil import to_stamp as _stamp
from multigait_sim.core import MODE_TORQUE, SimConfig, SimulationDiverged, Simulator
from multigait_sim.dynamics import JointDynamics
from multigait_sim.frames import FrameTree
from multigait_sim.timing import CommandTiming


class SimNode:
    """Owns the ROS node, publishers and the stepping thread; the physics is in Simulator."""

    def __init__(self, node, params: dict):
        from diagnostic_msgs.msg import DiagnosticArray
        from nav_msgs.msg import Odometry
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import Imu, JointState
        from std_msgs.msg import Float32MultiArray

        self.node = node
        self.log = node.get_logger()
        self.mode = params["mode"]
        if self.mode not in ("realtime", "lockstep"):
            raise ValueError(f"mode must be realtime or lockstep, got {self.mode!r}")
        require(params, positive=("lockstep_resend_s", "max_lag_s"),
                non_negative=("command_timeout", "lockstep_wait_subscribers", "latency_ms", "payload", "friction",
                              "init_noise", "max_command_delay_ms"))
        self.cfg = SimConfig(
            terrain=params["terrain"], seed=params["seed"], init_noise=params["init_noise"],
            latency_ms=params["latency_ms"],
            motor_strength=params["motor_strength"], pd_factor=params["pd_factor"],
            payload=params["payload"], friction=params["friction"],
            joint=JointDynamics(damping=params["joint_damping"], frictionloss=params["joint_frictionloss"],
                                armature=params["joint_armature"]),
        )
        self.sim = Simulator(self.cfg)
        steps_per_s = int(round(1.0 / self.cfg.timestep))
        self.js_every = self._divisor(steps_per_s, params["joint_state_rate"], "joint_state_rate")
        self.imu_every = self._divisor(steps_per_s, params["imu_rate"], "imu_rate")
        self.clock_every = self._divisor(steps_per_s, params["clock_rate"], "clock_rate")
        self.hm_every = self._divisor(steps_per_s, params["height_map_rate"], "height_map_rate")
        self.tf_every = 0 if params["tf_rate"] == 0 else self._divisor(steps_per_s, params["tf_rate"], "tf_rate")
        self.resend_s = params["lockstep_resend_s"]
        self.wait_subscribers = int(params["lockstep_wait_subscribers"])
        self.max_lag = params["max_lag_s"]
        self.command_timeout = float(params["command_timeout"])
        self.max_delay_s = float(params["max_command_delay_ms"]) * 1e-3
        self._last_cmd_sim: float | None = None     # sim time of the last applied command
        self._applied_stamp = -1.0                  # the stamp (state time) it answered
        self._pause_began: float | None = None      # wall time a hold for a late command began
        self.stance_entries = 0
        # Real time only: in lock-step every period waits for its command.
        self.timing = CommandTiming(self.cfg.control_period) if self.mode == "realtime" else None
        qos = topics.sensor_qos(topics.PUBLISHER_DEPTH)
        self.pub_js = node.create_publisher(JointState, topics.JOINT_STATES, qos)
        self.pub_imu = node.create_publisher(Imu, topics.IMU, qos)
        self.pub_odom = node.create_publisher(Odometry, topics.ODOM, qos)
        self.pub_contacts = node.create_publisher(Float32MultiArray, topics.FOOT_CONTACTS, qos)
        self.pub_hm = node.create_publisher(Float32MultiArray, topics.HEIGHT_MAP, qos)
        self.pub_clock = node.create_publisher(Clock, topics.CLOCK, topics.clock_qos(topics.PUBLISHER_DEPTH))
        self.pub_diag = node.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, 10)
        node.create_subscription(JointState, topics.JOINT_COMMAND, self._on_command, topics.command_qos())
        self._JointState, self._Imu, self._Odometry, self._Clock = JointState, Imu, Odometry, Clock
        self._start_viewer_topics(params)
        self._names = list(robot.JOINT_NAMES)
        self._lock = threading.Lock()
        self._cmd_event = threading.Event()
        self._pending: tuple[float, np.ndarray | None, np.ndarray | None] | None = None  # stamp, targets, effort
        self.period = self.cfg.control_period
        self.divergences = 0
        self.commands_rejected = 0
        self._stop = threading.Event()
        self._viewer = None
        if params["viewer"]:
            self._open_viewer()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self.log.info(
            f"sim: mode={self.mode} terrain={self.cfg.terrain} seed={self.cfg.seed} "
            f"joint_state_rate={steps_per_s // self.js_every} Hz"
        )

    @staticmethod
    def _divisor(steps_per_s: int, rate: float, name: str) -> int:
        if rate <= 0 or steps_per_s % int(round(steps_per_s / rate)) != 0:
            raise ValueError(f"{name} must divide {steps_per_s} Hz, got {rate}")
        return int(round(steps_per_s / rate))

    def _start_viewer_topics(self, params: dict) -> None:
        """Publishers of /tf, /tf_static and /robot_description; the latched two are sent now."""
        from std_msgs.msg import String

        self.frames = FrameTree(self.sim.model)
        self.pub_tf = None
        if self.tf_every:
            try:
                from geometry_msgs.msg import TransformStamped
                from tf2_msgs.msg import TFMessage
            except ImportError:
                self.log.warn("tf2_msgs is not installed (pip machine: python scripts/build_tf2_msgs.py builds "
                              "it): no /tf or /tf_static")
                self.tf_every = 0
            else:
                self._TFMessage, self._TransformStamped = TFMessage, TransformStamped
                self.pub_tf = self.node.create_publisher(TFMessage, topics.TF, topics.tf_qos())
                self.pub_tf_static = self.node.create_publisher(TFMessage, topics.TF_STATIC, topics.latched_qos())
                self.pub_tf_static.publish(self._tf_message(self.frames.static(), _stamp(self.sim.time)))
        if params["robot_description"]:
            from multigait_sim.urdf import urdf_from_model

            self.pub_description = self.node.create_publisher(String, topics.ROBOT_DESCRIPTION,
                                                              topics.latched_qos())
            self.pub_description.publish(String(data=urdf_from_model(self.sim.model)))

    def _tf_message(self, transforms, stamp):
        msg = self._TFMessage()
        for t in transforms:
            ts = self._TransformStamped()
            ts.header.stamp = stamp
            ts.header.frame_id = t.parent
            ts.child_frame_id = t.child
            tr = ts.transform.translation
            tr.x, tr.y, tr.z = (float(v) for v in t.translation)
            rot = ts.transform.rotation
            rot.w, rot.x, rot.y, rot.z = (float(v) for v in t.rotation)
            msg.transforms.append(ts)
        return msg

    def _open_viewer(self) -> None:
        import os

        if not os.environ.get("DISPLAY"):
            self.log.warn("viewer requested but no DISPLAY: running headless")
            return
        try:
            import mujoco.viewer

            self._viewer = mujoco.viewer.launch_passive(self.sim.model, self.sim.data)
        except Exception as exc:  # noqa: BLE001 - the viewer is optional
            self.log.warn(f"could not open the MuJoCo viewer ({exc}); running headless")

    def start(self) -> None:
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        self._cmd_event.set()
        self._thread.join(timeout=2.0)

    # ------------------------------------------------------------ callbacks
    def _on_command(self, msg) -> None:
        """A /joint_command (DESIGN.md): positions = PD targets; effort = joint torques (N m), added
        to the PD law with positions, applied as they are (the PD off) without (Simulator.set_command)."""
        pos = np.asarray(msg.position, float)
        eff = np.asarray(msg.effort, float)
        names = list(msg.name)
        if names and names != list(robot.JOINT_NAMES):
            if sorted(names) != sorted(robot.JOINT_NAMES):
                self._reject(f"/joint_command names {names} are not the A1's joints")
                return
            order = [names.index(n) for n in robot.JOINT_NAMES]
            pos = pos[order] if len(pos) == 12 else pos
            eff = eff[order] if len(eff) == 12 else eff
        if pos.size == 0 and eff.shape == (12,) and np.all(np.isfinite(eff)):
            pos = None
        elif pos.shape != (12,) or not np.all(np.isfinite(pos)):
            self._reject(f"/joint_command must carry 12 finite positions or 12 finite efforts, got {len(pos)} "
                         f"positions and {len(eff)} efforts")
            return
        if eff.size == 0:
            eff = None
        elif eff.shape != (12,) or not np.all(np.isfinite(eff)):
            self._reject(f"/joint_command effort must be empty or 12 finite numbers, got {len(eff)} values")
            return
        with self._lock:
            self._pending = (stamp_to_sec(msg.header.stamp), pos, eff)
        self._cmd_event.set()

    def _reject(self, why: str) -> None:
        self.commands_rejected += 1
        self.log.error(f"rejected {why}; keeping the last valid target")

    # --------------------------------------------------------------- stepping
    def _take_pending(self):
        with self._lock:
            p, self._pending = self._pending, None
            self._cmd_event.clear()
        return p

    def _run(self) -> None:
        try:
            if self.mode == "lockstep":
                self._run_lockstep()
            else:
                self._run_realtime()
        except Exception as exc:  # noqa: BLE001 - report, never die silently
            if self._stop.is_set() or not self.node.context.ok():
                return  # shutting down: the context went away under the stepping thread
            self.log.fatal(f"sim thread stopped: {exc}")
            self._diagnose(2, f"sim thread stopped: {exc}")

    def _run_realtime(self) -> None:
        t0 = time.perf_counter()
        self._publish(boundary=True)
        self.overruns = 0
        while not self._stop.is_set():
            p = self._take_pending()
            if p is not None:
                if self.sim.in_stance:
                    # A resuming controller should ramp in from where the joints are: say how far
                    # its first target is from them (a restarted policy node's ramp keeps it small).
                    jump = float(np.max(np.abs(np.asarray(p[1]) - self.sim.readings().q))) if p[1] is not None else 0.0
                    self.log.info(f"/joint_command is back: leaving the safe stance (first target {jump:.2f} rad "
                                  f"from the joints)", throttle_duration_sec=5.0)
                    self._diagnose(0, "commands resumed: left the safe stance", {"resume_jump_rad": f"{jump:.3f}"})
                self.sim.set_command(p[1], p[2])
                self.timing.on_command(self.sim.time, p[0])
                self._last_cmd_sim, self._applied_stamp, self._pause_began = self.sim.time, p[0], None
            elif self._command_stale() and not self.sim.in_stance:
                self.sim.enter_stance()
                self.stance_entries += 1
                why = f"no /joint_command for {self.command_timeout} s: safe stance (damped, crouched)"
                self.log.warn(f"{why} (#{self.stance_entries})", throttle_duration_sec=5.0)
                self._diagnose(1, why)
            if self._must_wait():
                if self._wait_for_command():
                    t0 = time.perf_counter() - self.sim.time
                    continue
            if not self._advance(1):
                t0 = time.perf_counter() - self.sim.time
                if self._last_cmd_sim is not None:
                    self._last_cmd_sim = self.sim.time
                continue
            lag = t0 + self.sim.time - time.perf_counter()
            if lag > 0:
                time.sleep(lag)
            elif lag < -self.max_lag:
                # Behind the wall clock by more than max_lag: drop the debt instead of
                # running flat out to catch up, which would publish faster than the rates.
                self.overruns += 1
                t0 = time.perf_counter() - self.sim.time
                if self.overruns % 50 == 1:
                    self.log.warn(f"real-time overrun #{self.overruns}: {-lag * 1e3:.0f} ms behind the wall clock")
            if self._viewer is not None and self.sim.step_count % 16 == 0:
                self._viewer.sync()

    def _command_stale(self) -> bool:
        last = self._last_cmd_sim
        return self.command_timeout > 0 and last is not None and self.sim.time - last > self.command_timeout + 1e-9

    #: wall seconds the sim holds its physics for one late command (max_command_delay_ms)
    #: before it takes the policy for dead
    PAUSE_LIMIT_S = 0.5

    def _must_wait(self) -> bool:
        """True when the state after the last one answered has waited max_delay_s for its command.

        A torque-only command (the convex MPC's) answers every /joint_states: its period is the
        joint-state period and it waits at most that long, since held torques, unlike held
        targets, have no PD to keep the legs in check."""
        if self.max_delay_s <= 0 or self._last_cmd_sim is None or self.sim.in_stance:
            return False
        if self.sim.mode == MODE_TORQUE:
            period = self.js_every * self.cfg.timestep
            delay = min(self.max_delay_s, period)
        else:
            period, delay = self.period, self.max_delay_s
        unanswered = self._applied_stamp + period
        return self.sim.time - unanswered >= delay - 0.5 * self.cfg.timestep

    def _wait_for_command(self) -> bool:
        """Hold the physics until a command is pending (True) or PAUSE_LIMIT_S has passed
        since this hold began (False: step on; the stance timeout takes over)."""
        if self._pause_began is None:
            self._pause_began = time.perf_counter()
        start = time.perf_counter()
        remaining = self._pause_began + self.PAUSE_LIMIT_S - start
        got = remaining > 0 and self._cmd_event.wait(timeout=remaining)
        self.timing.on_pause(time.perf_counter() - start)
        if not got:
            self.log.warn(f"no /joint_command for {self.PAUSE_LIMIT_S} s of wall time while holding the physics: "
                          f"stepping on", throttle_duration_sec=5.0)
        return bool(got) and not self._stop.is_set()

    #: wall seconds the lock-step start waits for its readers to acknowledge the t = 0 state
    ACK_TIMEOUT_S = 30.0

    def _await_first_state_acked(self) -> None:
        """Hold t = 0 until every matched reader of the sim's streams (/joint_states, /imu, /odom,
        /foot_contacts, /height_map, /clock) has acknowledged the first sample.

        Discovery is two-sided: this writer counts a reader as soon as it has discovered it, but
        the reader drops samples until it has discovered the writer too. Under load that took
        longer than any fixed wait (a recorder lost the first 55 ms of states in CI), and the
        writer's keep-last history no longer held them when it caught up. A reliable reader
        acknowledges only what it has accepted, so once the t = 0 state is acknowledged every
        later state reaches it. Every stream, not /joint_states alone: the demo's report lost the
        first /odom that way (its duration read 56.48 s in one run, 56.50 in the next), and the
        learned selector observes /imu and /height_map too.
        """
        from rclpy.duration import Duration

        deadline = time.monotonic() + self.ACK_TIMEOUT_S
        streams = [(topics.JOINT_STATES, self.pub_js), (topics.IMU, self.pub_imu), (topics.ODOM, self.pub_odom),
                   (topics.FOOT_CONTACTS, self.pub_contacts), (topics.HEIGHT_MAP, self.pub_hm),
                   (topics.CLOCK, self.pub_clock)]
        for name, pub in streams:
            while not self._stop.is_set() and not pub.wait_for_all_acked(Duration(seconds=0.1)):
                if time.monotonic() > deadline:
                    self.log.warning(f"lock-step: the first {name} was not acknowledged by every reader in "
                                     f"{self.ACK_TIMEOUT_S:.0f} s; going on (a reader may miss the start)")
                    return

    def _run_lockstep(self) -> None:
        if self.wait_subscribers > 0:
            self.log.info(f"lock-step: waiting for {self.wait_subscribers} /joint_states subscriptions")
            while self.pub_js.get_subscription_count() < self.wait_subscribers:
                if self._stop.wait(0.05):
                    return
            self._take_pending()
        self._publish(boundary=True)
        if self.wait_subscribers > 0:
            self._await_first_state_acked()
        last_pub = time.monotonic()
        while not self._stop.is_set():
            if not self._cmd_event.wait(timeout=0.05):
                if time.monotonic() - last_pub > self.resend_s:
                    self._publish(boundary=True)
                    last_pub = time.monotonic()
                continue
            p = self._take_pending()
            if p is None:
                continue
            stamp, target, effort = p
            if abs(stamp - self.sim.time) > 0.5 * self.cfg.timestep:
                continue  # a command for an earlier period (already answered)
            self.sim.set_command(target, effort)
            self._advance(self.sim.steps_per_control)
            last_pub = time.monotonic()
            if self._viewer is not None:
                self._viewer.sync()

    def _advance(self, n: int) -> bool:
        """Step n physics steps, publishing at the configured rates. False if it diverged and reset."""
        for _ in range(n):
            try:
                self.sim.step()
            except SimulationDiverged as exc:
                self.divergences += 1
                self.log.error(f"{exc}; resetting to the standing pose")
                self._diagnose(2, str(exc))
                self.sim.reset()
                self._publish(boundary=True)
                return False
            k = self.sim.step_count
            boundary = k % self.sim.steps_per_control == 0
            if boundary and self.timing is not None:
                self.timing.on_boundary()
            self._publish(boundary=boundary, k=k)
        return True

    def _publish(self, boundary: bool, k: int | None = None) -> None:
        """Publish what is due at physics step k; at a control boundary /imu then /joint_states
        go first (the policy's trigger), then /clock, /odom, /foot_contacts, /height_map."""
        k = self.sim.step_count if k is None else k
        js_due = boundary or k % self.js_every == 0
        imu_due = boundary or k % self.imu_every == 0
        clock_due = boundary or k % self.clock_every == 0
        tf_due = bool(self.tf_every) and k % self.tf_every == 0
        if not (js_due or imu_due or clock_due or tf_due):
            return
        stamp = _stamp(self.sim.time)
        r = self.sim.readings() if (js_due or imu_due or boundary) else None
        if imu_due:
            self._publish_imu(r, stamp)
        if js_due:
            js = self._JointState()
            js.header.stamp = stamp
            js.name = self._names
            js.position = r.q.tolist()
            js.velocity = r.qd.tolist()
            js.effort = r.tau.tolist()
            self.pub_js.publish(js)
        if clock_due:
            self.pub_clock.publish(self._Clock(clock=stamp))
        if tf_due:
            self.pub_tf.publish(self._tf_message(self.frames.moving(self.sim.data.qpos), stamp))
        if boundary:
            self._publish_odom(r, stamp)
            self.pub_contacts.publish(labelled_msg([("force", r.foot_force), ("contact", r.contact.astype(float))]))
            if k % self.hm_every == 0:
                hm = self.sim.height_map()  # multigait_sim.terrain.HEIGHT_MAP_XS / _YS
                self.pub_hm.publish(height_map_msg(hm, stamp))
            if k % (self.sim.steps_per_control * 50) == 0:
                self._report_running()

    def _report_running(self) -> None:
        """Once a second of sim time: 'running', or in real time a warning when a control period
        of the last second had no new command (the policy is late: the machine is loaded)."""
        if self.timing is None:
            self._diagnose(0, "running")
            return
        w, tot = self.timing.take(), self.timing.total
        extra = {"periods_missed": w.missed, "periods": w.periods, "commands_late": w.late,
                 "command_delay_ms_max": f"{w.delay_max_s * 1e3:.1f}",
                 "command_delay_ms_mean": f"{w.delay_mean_s * 1e3:.1f}", "paused_s": f"{w.paused_s:.3f}",
                 "periods_missed_total": tot.missed, "commands_late_total": tot.late}
        if w.missed:
            why = (f"late commands: {w.missed} of {w.periods} control periods without a new /joint_command, "
                   f"delay up to {w.delay_max_s * 1e3:.0f} ms (one period: {self.period * 1e3:.0f} ms); "
                   f"a loaded machine? lock-step mode waits for every command")
            self.log.warn(why, throttle_duration_sec=5.0)
            self._diagnose(1, why, extra)
        else:
            self._diagnose(0, "running", extra)

    def _publish_imu(self, r, stamp) -> None:
        imu = self._Imu()
        imu.header.stamp = stamp
        imu.header.frame_id = "base_link"
        w, x, y, z = r.base_quat
        imu.orientation.w, imu.orientation.x, imu.orientation.y, imu.orientation.z = w, x, y, z
        imu.angular_velocity.x, imu.angular_velocity.y, imu.angular_velocity.z = r.ang_vel_b.tolist()
        a = r.lin_acc_b
        imu.linear_acceleration.x, imu.linear_acceleration.y, imu.linear_acceleration.z = a.tolist()
        self.pub_imu.publish(imu)

    def _publish_odom(self, r, stamp) -> None:
        od = self._Odometry()
        od.header.stamp = stamp
        od.header.frame_id = "odom"
        od.child_frame_id = "base_link"
        p = od.pose.pose
        p.position.x, p.position.y, p.position.z = r.base_pos.tolist()
        w, x, y, z = r.base_quat
        p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z = w, x, y, z
        v = od.twist.twist
        v.linear.x, v.linear.y, v.linear.z = r.lin_vel_b.tolist()
        v.angular.x, v.angular.y, v.angular.z = r.ang_vel_b.tolist()
        self.pub_odom.publish(od)

    def _diagnose(self, level: int, message: str, extra: dict | None = None) -> None:
        self.pub_diag.publish(diagnostic(self.sim.time, "multigait_sim", level, message, {
            "sim_time": f"{self.sim.time:.3f}", "divergences": self.divergences, "safe_stance": self.sim.in_stance,
            "stance_entries": self.stance_entries,
            "commands_rejected": self.commands_rejected, **(extra or {})}))


PARAMS = {
    "mode": "realtime",
    "terrain": "flat",
    "seed": 0,
    "init_noise": 0.0,
    "joint_state_rate": 200.0,
    "imu_rate": 50.0,
    "clock_rate": 50.0,
    "height_map_rate": 5.0,
    "tf_rate": 50.0,
    "robot_description": True,
    "latency_ms": 0.0,
    "motor_strength": 1.0,
    "pd_factor": 1.0,
    "payload": 0.0,
    "friction": 1.0,
    "joint_damping": JointDynamics.damping,
    "joint_frictionloss": JointDynamics.frictionloss,
    "joint_armature": JointDynamics.armature,
    "lockstep_resend_s": 0.5,
    "lockstep_wait_subscribers": 0,
    "max_lag_s": 0.02,
    "command_timeout": 0.06,
    # one control period: Table 2's largest action latency, which the policies were trained with
    "max_command_delay_ms": SimConfig.control_period * 1e3,
    "viewer": False,
}


def main() -> int:
    return run_node("sim", SimNode, PARAMS)


if __name__ == "__main__":
    raise SystemExit(main())
