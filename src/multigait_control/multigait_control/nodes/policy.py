"""The ``policy`` node: a thin ROS shell around multigait_control.core.policy_runner.PolicyRunner.

Ticks at 50 Hz of sim time: a tick is due whenever /joint_states crosses a multiple of
``control_dt``, and runs once /imu of the same instant is there. Without ``use_sim_time``
(a real robot's driver, wall-stamped states at any rate) a tick is due at the first state
of each ``control_dt`` slot of its stamps and takes the newest /imu, which must be within
``control_dt`` of it. The gait command in
force at tick t is the newest valid /gait_command stamped at or before t - gait_delay.
In lock-step mode (``lockstep:=true``) a tick also waits (up to ``lockstep_wait_s``
wall seconds) for the selector's command of the latest 200 ms slot, so that two runs
with one seed are identical; the node's first tick waits for what it misses without that
timeout (peers that are still starting), saying so on the log every 5 s.

Velocity command: from /cmd_vel through CommandFilter; once a /cmd_vel_stamped message
arrives the node follows that stream instead (the newest command stamped at or before the
tick; in lock-step a tick waits for the command of its own stamp), which is how
``replay --redrive --exact`` reproduces a recorded run and how a lock-step command
profile drives the stack deterministically (``stamped_commands:=true``: expect the
stamped stream from t = 0 and wait for it from the first tick). Every tick publishes the
command it used on /cmd_vel_applied (TwistStamped, stamp = the tick).

The node ticks only while /joint_command has a subscriber, so that a restarted node's start
ramp begins when the sim (or driver) takes its targets, not before.

Watchdog: no /joint_states or /imu for ``state_timeout`` wall seconds puts the node in
its safe state (said on the log and /diagnostics): it publishes the last measured joint
positions as targets once and then nothing, so the sim, missing /joint_command, moves the
robot to its crouched damped stance from where it is (no jump to the nominal pose). A
non-finite policy output is never published (the measured joint positions instead).

Parameters: policy_dir, gaits (comma list of the policies to load, default all three),
lockstep, state_timeout, cmd_timeout, gait_delay, lockstep_wait_s, selector_period,
stamped_commands, lockstep_wait_subscribers, cmd_accel (m/s^2: the forward command reaches the
policy slewed at most this fast on sim time, core.commands.CommandSlew; default
CommandLimits.accel, 1.0; 0: steps pass),
switch_blend_s (s: cross-fade the gait weights over this long when they change,
PolicyConfig.switch_blend_s; default 0.3; 0: switch at once, as the paper),
stand_after_s (s: a zero command held this long fades into the nominal stance and stands,
PolicyConfig.stand_after_s; default 0.3; 0: the policy runs at every command).
"""

from __future__ import annotations

import time

import numpy as np

from multigait_control.core.commands import CommandFilter, CommandLimits, CommandSlew, StampedCommands
from multigait_control.core.paths import policy_dir as policy_dir_default
from multigait_control.core.policy_file import PolicyConfig, PolicyIncompatible, load_policy_dir
from multigait_control.core.policy_runner import PolicyRunner, hold_pose
from multigait_msgs_py import robot, topics
from multigait_msgs_py.codec import CodecError, gait_command_from_msg, labelled_msg
from multigait_msgs_py.gait_table import GAIT_NAMES
from multigait_msgs_py.rosutil import ImuByStamp, diagnostic, require, run_node, stamp_to_sec, to_stamp

#: Tolerance (s) when comparing sim times on the control grid.
EPS = 1e-6


class PolicyNode:
    def __init__(self, node, params: dict):
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import Twist, TwistStamped
        from sensor_msgs.msg import Imu, JointState
        from std_msgs.msg import Float32MultiArray

        self.node = node
        self.log = node.get_logger()
        require(params, positive=("state_timeout", "cmd_timeout", "selector_period"),
                non_negative=("gait_delay", "lockstep_wait_s", "lockstep_wait_subscribers", "cmd_accel",
                              "switch_blend_s", "stand_after_s"))
        self.config = PolicyConfig(gait_delay=params["gait_delay"], switch_blend_s=params["switch_blend_s"],
                                   stand_after_s=params["stand_after_s"])
        policy_dir = params["policy_dir"] or str(policy_dir_default())
        gaits = tuple(g.strip() for g in params["gaits"].split(",") if g.strip())
        try:
            policies = load_policy_dir(policy_dir, self.config, gaits)
        except PolicyIncompatible as exc:
            raise ValueError(str(exc)) from None
        self.runner = PolicyRunner(policies, self.config)
        self.lockstep = params["lockstep"]
        self.sim_time = bool(node.get_parameter("use_sim_time").value)
        self.state_timeout = params["state_timeout"]
        self.lockstep_wait = params["lockstep_wait_s"]
        self.selector_period = params["selector_period"]
        self.filter = CommandFilter(CommandLimits(timeout=params["cmd_timeout"]))
        self.stamped = StampedCommands(CommandLimits(timeout=params["cmd_timeout"]))
        self.slew = CommandSlew(params["cmd_accel"])
        self._hold: np.ndarray | None = None  # targets while waiting for the first /gait_command
        # Expect /cmd_vel_stamped from t = 0 (a lock-step profile): wait for it from the first tick.
        self.expect_stamped = bool(params["stamped_commands"])
        # Lock-step: hold the first tick until /cmd_vel_applied has this many subscriptions (a
        # recorder), so a recording of it starts at t = 0 like the sim's /joint_states.
        self.wait_applied = int(params["lockstep_wait_subscribers"])
        self.gait_queue: list[tuple[float, object]] = []
        self.js = None
        self.pending_js = None
        self.imus = ImuByStamp()
        self.js_wall = self.imu_wall = None
        self.first_state_wall: float | None = None  # when the first /joint_states came
        self.last_tick: float | None = None
        self.pending_since: float | None = None
        self.safe = False
        self.safe_reason = ""
        self.ticks = 0
        self.rejected = 0
        self.tick_times: list[float] = []
        self._last_cmd = None  # the last /joint_command sent, re-sent when the lock-step sim asks again
        self._JointState = JointState
        self._TwistStamped = TwistStamped
        qos = topics.sensor_qos()
        self.pub_cmd = node.create_publisher(JointState, topics.JOINT_COMMAND, topics.command_qos())
        self.pub_applied = node.create_publisher(TwistStamped, topics.CMD_VEL_APPLIED, topics.command_qos(50))
        self.pub_phase = node.create_publisher(Float32MultiArray, topics.GAIT_PHASE, qos)
        self.pub_diag = node.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, 10)
        node.create_subscription(JointState, topics.JOINT_STATES, self._on_js, qos)
        node.create_subscription(Imu, topics.IMU, self._on_imu, qos)
        node.create_subscription(Twist, topics.CMD_VEL, self._on_cmd_vel, topics.command_qos())
        node.create_subscription(TwistStamped, topics.CMD_VEL_STAMPED, self._on_cmd_stamped,
                                 topics.command_qos(1000))
        node.create_subscription(Float32MultiArray, topics.GAIT_COMMAND, self._on_gait, topics.gait_qos())
        # On the steady clock: with use_sim_time the node's clock stops with the sim, and the
        # watchdog is what notices that the sim has stopped.
        from rclpy.clock import Clock, ClockType

        node.create_timer(0.05, self._watchdog, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.log.info(f"policy: loaded {', '.join(sorted(policies))} from {policy_dir}; lockstep={self.lockstep}")
        untrained = sorted(g for g, p in policies.items() if p.metadata.get("untrained"))
        if untrained:
            self.log.warn(f"UNTRAINED policies loaded ({', '.join(untrained)}): for tests and benchmarks only")

    # ------------------------------------------------------------ callbacks
    def _on_js(self, msg) -> None:
        if list(msg.name) != list(robot.JOINT_NAMES) or len(msg.position) != 12 or len(msg.velocity) != 12:
            self.log.error("ignoring /joint_states without the A1's 12 joints in order", throttle_duration_sec=5.0)
            return
        self.js = msg
        self.js_wall = time.monotonic()
        if self.first_state_wall is None:
            self.first_state_wall = self.js_wall
        t = stamp_to_sec(msg.header.stamp)
        dt = self.config.control_dt
        if self.last_tick is not None and t < self.last_tick - 0.5:
            # A restarted simulator starts again at t = 0: restart this node's clock-bound
            # state (ticks, history and phase, gait commands stamped on the old timeline).
            self.log.warn(f"state time went back from {self.last_tick:.2f} s to {t:.2f} s: restarting the runner")
            self.last_tick = None
            self.pending_js = None
            self.gait_queue.clear()
            self.stamped = StampedCommands(self.stamped.limits)
            self.runner.reset()
            self.slew.reset()
        if self.sim_time:
            due = abs(round(t / dt) * dt - t) < EPS and (self.last_tick is None or t > self.last_tick + EPS)
        else:  # wall stamps: the first state of each control slot
            due = self.last_tick is None or np.floor(t / dt + EPS) > np.floor(self.last_tick / dt + EPS)
        if due:
            self.pending_js = msg
        elif self.lockstep and self._last_cmd is not None and self.last_tick is not None \
                and abs(t - self.last_tick) < EPS:
            # The lock-step sim re-sends the state it waits on: answer again in case the
            # first answer was lost, or the run would stop here.
            self.pub_cmd.publish(self._last_cmd)
        self._try_tick()

    def _on_imu(self, msg) -> None:
        self.imus.add(msg)
        self.imu_wall = time.monotonic()
        self._try_tick()

    def _on_cmd_vel(self, msg) -> None:
        self.filter.update_twist(msg, time.monotonic(), self.log)

    def _on_cmd_stamped(self, msg) -> None:
        first = not self.stamped.active
        t, v, w = stamp_to_sec(msg.header.stamp), msg.twist.linear, msg.twist.angular
        ok, why = self.stamped.add(t, v.x, v.y, w.z)
        if why:
            (self.log.warn if ok else self.log.error)(why, throttle_duration_sec=1.0)
        if ok and first:
            self.log.info(f"{topics.CMD_VEL_STAMPED} from t={t:.3f} s: following it instead of {topics.CMD_VEL}")
        self._try_tick()

    def _on_gait(self, msg) -> None:
        try:
            cmd = gait_command_from_msg(msg)
        except CodecError as exc:
            self.rejected += 1
            self.log.error(f"rejected /gait_command: {exc}; keeping the last valid one")
            return
        missing = [g for g, w in zip(GAIT_NAMES, cmd.weights) if w > 0 and g not in self.runner.policies]
        if missing:
            self.rejected += 1
            self.log.error(f"rejected /gait_command for {missing}: not loaded (parameter gaits)",
                           throttle_duration_sec=5.0)
            return
        stamp = self._gait_stamp()
        self.gait_queue.append((stamp, cmd))
        self.gait_queue.sort(key=lambda x: x[0])
        del self.gait_queue[:-20]
        self._try_tick()

    def _gait_stamp(self) -> float:
        """Sim time a /gait_command belongs to.

        Float32MultiArray has no header, so the receipt time (latest /joint_states stamp)
        is rounded to the selector's slot grid: the selector ticks on that grid, and its
        command can arrive just before or after this node sees the slot's /joint_states.
        """
        if self.js is None:
            return 0.0
        t = stamp_to_sec(self.js.header.stamp)
        if not self.sim_time:
            return t  # wall stamps: no selector slot grid to snap to
        return float(np.round(t / self.selector_period) * self.selector_period)

    # ----------------------------------------------------------------- ticks
    def _gait_for(self, t: float):
        usable = [c for s, c in self.gait_queue if s <= t - self.config.gait_delay + EPS]
        return usable[-1] if usable else None

    def _lockstep_missing(self, t: float) -> str:
        """What the lock-step tick at t still waits for ('' = nothing)."""
        slot = np.floor(max(t - self.config.gait_delay, 0.0) / self.selector_period + EPS) * self.selector_period
        if not any(s >= slot - EPS for s, _ in self.gait_queue):
            return topics.GAIT_COMMAND
        if (self.stamped.active or self.expect_stamped) and not self.stamped.covers(t, from_start=self.expect_stamped):
            return topics.CMD_VEL_STAMPED
        return ""

    def _try_tick(self) -> None:
        js = self.pending_js
        if js is None:
            return
        if self.lockstep and self.ticks == 0 and self.pub_applied.get_subscription_count() < self.wait_applied:
            self.log.info(f"lock-step: waiting for {self.wait_applied} {topics.CMD_VEL_APPLIED} subscriptions",
                          throttle_duration_sec=5.0)
            return  # the watchdog timer retries
        # /imu of the state's instant (sim time), or the newest within control_dt (wall stamps)
        imu = self.imus.for_state(js, exact=self.sim_time, within=self.config.control_dt)
        if imu is None:
            return
        if self.pub_cmd.get_subscription_count() == 0:
            # Nobody takes the targets yet (a sim or driver still matching it): start the runner,
            # and so its ramp from the measured joints, only once someone does.
            self.log.info(f"no {topics.JOINT_COMMAND} subscriber yet: not ticking", throttle_duration_sec=5.0)
            self.pending_js = None
            return
        t = stamp_to_sec(js.header.stamp)
        missing = self._lockstep_missing(t) if self.lockstep else ""
        if missing and self.ticks == 0:
            # A peer still starting (a loaded machine can take many seconds to import torch and
            # discover) is waited for without the timeout: a first tick run on a timeout would
            # make two lock-step runs of one seed differ.
            self.log.info(f"lock-step: waiting for the first {missing}", throttle_duration_sec=5.0)
            return  # the watchdog timer retries
        if missing:
            if self.pending_since is None:
                self.pending_since = time.monotonic()
            if time.monotonic() - self.pending_since < self.lockstep_wait:
                return
            self.log.warn(f"no {missing} for t={t:.2f} s after {self.lockstep_wait} s; using the last one")
        self.pending_since = None
        self.pending_js = None
        self._tick(t, js, imu)

    def _tick(self, t: float, js, imu) -> None:
        t0 = time.perf_counter()
        self.last_tick = t
        if self.safe:
            self.log.info("state streams are back: leaving the safe stance")
            self.safe = False
            self.runner.reset()
            self.slew.reset()
        gait = self._gait_for(t)
        command = self.stamped.at(t)
        if command is None:
            command = self.filter.current(time.monotonic())
        command = self.slew.apply(command, t)
        self._publish_applied(t, command)
        if gait is None:
            # Hold the pose found at the first waiting tick (the sim's crouched safe stance after
            # a restart of this node), not the nominal pose: no jump in the targets.
            if self._hold is None:
                self._hold = hold_pose(js.position)
            target = self._hold.copy()
            self.log.info("waiting for /gait_command: holding the pose", throttle_duration_sec=5.0)
            phase = None
        else:
            self._hold = None
            q = np.asarray(js.position, float)
            qd = np.asarray(js.velocity, float)
            o, w = imu.orientation, imu.angular_velocity
            quat = np.array([o.w, o.x, o.y, o.z])
            res = self.runner.tick(q, qd, quat, np.array([w.x, w.y, w.z]), command, gait)
            if res.safe:
                self.log.error(f"{res.reason}: publishing the stance instead")
                self._diag(2, res.reason)
            target = res.target
            phase = res
        self._publish_target(t, target)
        if phase is not None:
            msg = labelled_msg([("signal", phase.signal), ("phase", phase.phase), ("swing", phase.swing)])
            self.pub_phase.publish(msg)
        self.ticks += 1
        self.tick_times.append(time.perf_counter() - t0)
        del self.tick_times[:-1000]
        if self.ticks % 250 == 0:
            self._diag(0, "running")

    def _publish_target(self, t: float, target: np.ndarray) -> None:
        cmd = self._JointState()
        cmd.header.stamp = to_stamp(t)
        cmd.name = list(robot.JOINT_NAMES)
        cmd.position = [float(x) for x in target]
        self.pub_cmd.publish(cmd)
        self._last_cmd = cmd

    def _publish_applied(self, t: float, command: np.ndarray) -> None:
        msg = self._TwistStamped()
        msg.header.stamp = to_stamp(t)
        msg.twist.linear.x, msg.twist.linear.y, msg.twist.angular.z = (float(c) for c in command)
        self.pub_applied.publish(msg)

    def _watchdog(self) -> None:
        if self.pending_js is not None:
            self._try_tick()  # a lock-step tick waiting for /gait_command may have timed out
        now = time.monotonic()
        if self.js_wall is None or self.safe:
            return
        # A stream not seen yet is stale only once the timeout has passed since the first
        # state: on a loaded machine /imu was matched more than one watchdog period after
        # /joint_states, and the node went into its stance at start-up (test_faults, 1 in 13).
        since = {n: (w if w is not None else self.first_state_wall)
                 for n, w in (("/joint_states", self.js_wall), ("/imu", self.imu_wall))}
        stale = [n for n, w in since.items() if now - w > self.state_timeout]
        if stale and not self.lockstep:
            self.safe = True
            self.safe_reason = f"no {' or '.join(stale)} for {self.state_timeout} s"
            self.log.error(f"{self.safe_reason}: holding the joints where they are, no more targets "
                           f"(the sim's watchdog takes the robot to its damped stance)")
            self._diag(2, self.safe_reason)
            if self.js is not None:
                self._publish_target(stamp_to_sec(self.js.header.stamp), hold_pose(self.js.position))

    def _diag(self, level: int, message: str) -> None:
        t = stamp_to_sec(self.js.header.stamp) if self.js is not None else 0.0
        p = np.percentile(self.tick_times, [50, 99]) * 1e3 if self.tick_times else [0.0, 0.0]
        self.pub_diag.publish(diagnostic(t, "multigait_policy", level, message, {
            "ticks": self.ticks, "gait_commands_rejected": self.rejected, "safe": self.safe,
            "tick_ms_p50": f"{p[0]:.3f}", "tick_ms_p99": f"{p[1]:.3f}"}))


PARAMS = {
    "policy_dir": "",
    "gaits": "walk,trot,gallop",
    "lockstep": False,
    "state_timeout": 0.5,
    "cmd_timeout": 1.0,
    "gait_delay": 0.02,
    "lockstep_wait_s": 2.0,
    "stamped_commands": False,
    "lockstep_wait_subscribers": 0,
    "selector_period": 0.2,
    "cmd_accel": CommandLimits.accel,
    "switch_blend_s": PolicyConfig.switch_blend_s,
    "stand_after_s": PolicyConfig.stand_after_s,
}


def main() -> int:
    return run_node("policy", PolicyNode, PARAMS)


if __name__ == "__main__":
    raise SystemExit(main())
