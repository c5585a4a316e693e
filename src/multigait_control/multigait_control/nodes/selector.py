"""The ``selector`` node: publishes /gait_command at 5 Hz of sim time.

Modes (parameter ``mode``):
    fsm     Table 5 on the filtered forward speed command; with ``speed_guard`` (default) a
            switch down to another gait waits (at most 2 s, then the lower gait at its faster
            frequency) until the robot's forward speed on /odom (the mean over 0.5 s up to the
            previous control boundary) is in the lower gait's row (core.selection.GuardedFsm;
            without /odom, Table 5 alone);
    fixed   ``gait`` at ``frequency`` Hz (offsets and duty from Table 4; frequency <= 0: nominal);
    learned the RL selector at ``<policy_dir>/selector.pt`` (core.selection.LearnedSelector, a
            clear startup error without it) at every tick on the observation of
            core.selector_observation.LiveSelectorInputs: the command, and of the tick's
            instant t the last /height_map and the 50 Hz proprioceptive history from
            /joint_states paired with /imu by stamp, and its previous decision; until it has
            them (0.5 s of states and a height map), the FSM. In lock-step a tick waits (up to
            ``lockstep_wait_s``) for the state and the stamped height map of its own instant,
            so two runs of one seed decide alike. Its
            decisions are held by core.selection.DecisionFilter (parameter ``decision_filter``,
            "margin:min_dwell_s:frequency_smoothing" or "none"; default the stack's);
    auto    (default) learned when ``<policy_dir>/selector.pt`` loads and was trained over the
            gait policy files installed there (their sha256), else fsm with a warning saying why.

With ``use_sim_time`` (what bring-up and the launch file set) a tick is due whenever /clock
crosses a multiple of ``period`` (0.2 s); the sim publishes /clock at every control
boundary, so in lock-step the tick falls exactly on the slot. Without it (a real robot, or
beside another simulator; no /clock) a wall-clock timer ticks at 1 / ``period``. /cmd_vel is
validated by multigait_control.core.commands.CommandFilter (NaN/inf rejected, range
clamped with a warning, a stale command decays to standing). Once /cmd_vel_stamped
arrives (a command profile, a re-drive), the tick at t takes the command stamped at or
before t instead; with ``stamped_commands`` (a lock-step profile) it expects that stream
from t = 0, and with ``lockstep`` a tick waits (up to ``lockstep_wait_s`` wall seconds)
until the command of its stamp has arrived, so the gait chosen never depends on when
messages arrive (the first tick waits without that timeout, for a profile still starting).

In lock-step the guard's tick also waits (up to ``lockstep_wait_s``) for /odom of the
previous control boundary, which the sim sends before it advances.

Parameters: mode, gait, frequency, period, policy_dir, cmd_timeout, lockstep,
lockstep_wait_s, stamped_commands, lockstep_wait_subscribers, cmd_accel (m/s^2: the FSM
selects on the forward command slewed as the policy node slews it; default 1.0; 0: on the raw command),
speed_guard, decision_filter.
"""

from __future__ import annotations

import time
from collections import deque
from dataclasses import replace
from pathlib import Path

import numpy as np

from multigait_control.core.commands import CommandFilter, CommandLimits, CommandSlew, StampedCommands
from multigait_control.core.paths import policy_dir as default_policy_dir
from multigait_control.core.policy_file import PolicyConfig
from multigait_control.core.selection import (
    DEFAULT_DECISION_FILTER,
    DecisionFilter,
    DecisionFilterConfig,
    GuardedFsm,
    LearnedSelector,
    SpeedWindow,
    fixed_select,
    fsm_select,
    learned_selector_available,
)
from multigait_control.core.selector_observation import LiveSelectorInputs
from multigait_msgs_py import robot, topics
from multigait_msgs_py.codec import gait_command_msg, height_map_from_msg
from multigait_msgs_py.gait_table import GAIT_NAMES
from multigait_msgs_py.rosutil import ImuByStamp, diagnostic, require, run_node, stamp_to_sec

EPS = 1e-6
#: Wall seconds a selector out of lock-step waits at start for a velocity command (see __init__):
#: DDS discovery of the command publisher took up to 1.7 s here under load.
STARTUP_WAIT_S = 3.0
#: /joint_states (first of their control slot) that wait for their /imu before the oldest is
#: left out: 0.16 s, far beyond the two streams' skew (both come from one sim step).
MAX_UNPAIRED = 8

class SelectorNode:
    def __init__(self, node, params: dict):
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import Twist, TwistStamped
        from nav_msgs.msg import Odometry
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import Imu, JointState
        from std_msgs.msg import Float32MultiArray

        self.node = node
        self.log = node.get_logger()
        require(params, positive=("period", "cmd_timeout"),
                non_negative=("lockstep_wait_s", "lockstep_wait_subscribers", "cmd_accel"))
        self.mode = params["mode"]
        self.period = params["period"]
        policy_dir = Path(params["policy_dir"] or default_policy_dir())
        if self.mode == "fixed":
            self.fixed = fixed_select(params["gait"], params["frequency"])
        elif self.mode == "auto":
            self.learned, why = learned_selector_available(policy_dir)
            self.mode = "learned" if self.learned is not None else "fsm"
            if self.learned is None:
                self.log.warn(f"selector: no usable learned selector ({why}); running the FSM (Table 5)")
        elif self.mode == "learned":
            self.learned = LearnedSelector(policy_dir / "selector.pt")
            bad = self.learned.gait_policy_mismatch(policy_dir)
            if bad:
                self.log.warn(f"selector: {self.learned.path} was trained over other gait policies than the "
                              f"installed {bad}; running it as asked (mode:=learned)")
        elif self.mode != "fsm":
            raise ValueError(f"mode must be auto, learned, fsm or fixed, got {self.mode!r}")
        if self.mode == "learned":
            self.inputs = LiveSelectorInputs(self.learned.config, PolicyConfig.control_dt)
            # /imu and /joint_states of one instant arrive on two subscriptions in either order:
            # the first state of each control slot waits here for the /imu of its stamp.
            self.imus = ImuByStamp()
            self.unpaired: deque = deque()
            self.queued_slot: int | None = None
            cfg = DecisionFilterConfig.parse(params["decision_filter"])
            self.decisions = DecisionFilter(replace(cfg, period_s=self.period))
        self.filter = CommandFilter(CommandLimits(timeout=params["cmd_timeout"]))
        self.stamped = StampedCommands(CommandLimits(timeout=params["cmd_timeout"]))
        self.slew = CommandSlew(params["cmd_accel"])
        self.speed_guard = self.mode == "fsm" and bool(params["speed_guard"])
        self.speeds = SpeedWindow()
        self.fsm = GuardedFsm(self.speed_guard)
        self.control_dt = PolicyConfig.control_dt
        self._last_t = 0.0
        self.expect_stamped = bool(params["stamped_commands"])
        self.lockstep = bool(params["lockstep"])
        self.lockstep_wait = float(params["lockstep_wait_s"])
        self.pending: tuple[float, float] | None = None  # (tick time, wall time it became due)
        # Lock-step: hold the first tick until /gait_command has this many subscriptions (the
        # policy node and a recorder), so a recording of it starts at t = 0.
        self.wait_subscribers = int(params["lockstep_wait_subscribers"])
        self.ticks = 0
        self.last_slot: int | None = None
        self.current = None
        self.switches = 0
        self.pub = node.create_publisher(Float32MultiArray, topics.GAIT_COMMAND, topics.gait_qos())
        self.pub_diag = node.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, 10)
        node.create_subscription(Twist, topics.CMD_VEL, self._on_cmd_vel, topics.command_qos())
        node.create_subscription(TwistStamped, topics.CMD_VEL_STAMPED, self._on_cmd_stamped, topics.command_qos(1000))
        # Out of lock-step, a selector that starts (or restarts) beside a running stack holds
        # its first ticks until it hears a velocity command, for up to STARTUP_WAIT_S, rather
        # than switching the robot to the gait of a zero command (the gait in force stays).
        self.started_wall = time.monotonic()
        self.sim_time = bool(node.get_parameter("use_sim_time").value)
        if self.sim_time:
            node.create_subscription(Clock, topics.CLOCK, self._on_clock, topics.clock_qos())
        else:
            node.create_timer(self.period, self._on_wall_timer)
        if self.speed_guard:
            node.create_subscription(Odometry, topics.ODOM, self._on_odom, topics.sensor_qos())
        if self.mode == "learned":
            # Only the learned selector looks at the robot; fsm and fixed need the clock alone,
            # which spares them 500 to 1000 /joint_states callbacks per second.
            # 1 s of /joint_states at the sim's 200 Hz: the lock-step sim may run a gait delay ahead
            node.create_subscription(JointState, topics.JOINT_STATES, self._on_js, topics.sensor_qos(200))
            node.create_subscription(Imu, topics.IMU, self._on_imu, topics.sensor_qos())
            node.create_subscription(Float32MultiArray, topics.HEIGHT_MAP, self._on_height_map, topics.sensor_qos())
        self.log.info(f"selector: mode={self.mode}, ticks on {'/clock' if self.sim_time else 'the wall clock'}")

    def _on_cmd_vel(self, msg) -> None:
        self.filter.update_twist(msg, time.monotonic(), self.log)

    def _on_odom(self, msg) -> None:
        self.speeds.add(stamp_to_sec(msg.header.stamp), msg.twist.twist.linear.x)
        self._try_tick()

    def _guard_until(self, t: float) -> float:
        """Newest /odom stamp the tick at t uses: the previous control boundary's, which the
        lock-step sim has sent before it advanced to t (this boundary's may come after /clock)."""
        return t - self.control_dt

    def _on_cmd_stamped(self, msg) -> None:
        v, w = msg.twist.linear, msg.twist.angular
        ok, why = self.stamped.add(stamp_to_sec(msg.header.stamp), v.x, v.y, w.z)
        if why:
            (self.log.warn if ok else self.log.error)(why, throttle_duration_sec=1.0)
        self._try_tick()

    def _try_tick(self) -> None:
        """Run the pending tick unless, in lock-step, its stamped command is still to come."""
        if self.pending is None:
            return
        t, since = self.pending
        if self.lockstep and self.ticks == 0 and self.pub.get_subscription_count() < self.wait_subscribers:
            self.log.info(f"lock-step: waiting for {self.wait_subscribers} {topics.GAIT_COMMAND} subscriptions",
                          throttle_duration_sec=5.0)
            return  # the lock-step sim resends /clock, which retries
        waiting = self.lockstep and (self.stamped.active or self.expect_stamped) \
            and not self.stamped.covers(t, from_start=self.expect_stamped)
        odom_due = self.lockstep and self.speed_guard and self._guard_until(t) >= -EPS \
            and (self.speeds.latest is None or self.speeds.latest < self._guard_until(t) - EPS)
        inputs_due = self.inputs.missing(t) if self.lockstep and self.mode == "learned" else ""
        if waiting and self.ticks == 0:
            # the command profile may still be starting: a first tick run on the timeout would
            # make two lock-step runs of one seed differ
            self.log.info(f"lock-step: waiting for the first {topics.CMD_VEL_STAMPED}", throttle_duration_sec=5.0)
            return  # the lock-step sim resends /clock, which retries
        if (waiting or odom_due or inputs_due) and time.monotonic() - since < self.lockstep_wait:
            return
        if waiting:
            self.log.warn(f"no /cmd_vel_stamped for t={t:.2f} s after {self.lockstep_wait} s; using the last one")
        if odom_due:
            self.log.warn(f"no /odom for t={self._guard_until(t):.2f} s after {self.lockstep_wait} s; "
                          "the downshift guard uses what it has")
        if inputs_due:
            self.log.warn(f"no {inputs_due} for t={t:.2f} s after {self.lockstep_wait} s; "
                          "the learned selector decides on what it has")
        self.pending = None
        self.ticks += 1
        self._tick(t)

    def _on_js(self, msg) -> None:
        if list(msg.name) != list(robot.JOINT_NAMES):
            return
        slot = int(np.floor(stamp_to_sec(msg.header.stamp) / self.control_dt + EPS))
        if self.queued_slot is not None and slot < self.queued_slot:
            self.unpaired.clear()  # a restarted sim
        elif self.queued_slot is not None and slot == self.queued_slot:
            return  # the selector keeps the first state of each control slot
        self.queued_slot = slot
        self.unpaired.append(msg)
        self._pair_states()

    def _on_imu(self, msg) -> None:
        self.imus.add(msg)
        self._pair_states()

    def _pair_states(self) -> None:
        """Hand the queued states, oldest first, to the inputs once each has its /imu."""
        while self.unpaired:
            js = self.unpaired[0]
            imu = self.imus.for_state(js, exact=self.sim_time, within=self.control_dt)
            if imu is None and len(self.unpaired) <= MAX_UNPAIRED:
                break
            self.unpaired.popleft()
            if imu is None:
                self.log.warn(f"no /imu for the /joint_states of t={stamp_to_sec(js.header.stamp):.3f} s: "
                              "left out of the learned selector's history", throttle_duration_sec=5.0)
                continue
            o, w = imu.orientation, imu.angular_velocity
            self.inputs.add_state(stamp_to_sec(js.header.stamp), js.position, js.velocity,
                                  (o.w, o.x, o.y, o.z), (w.x, w.y, w.z))
        self._try_tick()

    def _on_height_map(self, msg) -> None:
        try:
            heights, stamp = height_map_from_msg(msg, self.inputs.config.height_map_size)
        except ValueError as exc:
            self.log.error(f"rejected {topics.HEIGHT_MAP}: {exc}", throttle_duration_sec=5.0)
            return
        self.inputs.set_height_map(heights, stamp)
        self._try_tick()

    def _on_wall_timer(self) -> None:
        # Every timer callback is a tick, at its own time: rounding wall times to slots would
        # drop a tick whenever the timer's jitter straddles a slot boundary.
        self.last_slot = (self.last_slot or 0) + 1
        self.pending = (self.node.get_clock().now().nanoseconds * 1e-9, time.monotonic())
        self._try_tick()

    def _on_clock(self, msg) -> None:
        self._on_time(stamp_to_sec(msg.clock))

    def _on_time(self, t: float) -> None:
        slot = int(np.floor(t / self.period + EPS))
        if self.last_slot is not None and slot <= self.last_slot:
            self._try_tick()  # a waiting tick may have timed out (the lock-step sim resends /clock)
            if slot < self.last_slot:
                self.log.warn("sim time went backwards: restarting the selector's clock")
                self.last_slot = None
                self.pending = None
            return
        self.last_slot = slot
        if self.pending is not None:  # a newer slot while one waits: run the old one as it is
            self.pending = (self.pending[0], -float("inf"))
            self._try_tick()
        self.pending = (slot * self.period, time.monotonic())
        self._try_tick()

    def _waiting_for_command(self) -> bool:
        """At start out of lock-step: no velocity command heard yet, and one may still come
        (STARTUP_WAIT_S, or up to 4x that while a /cmd_vel publisher is on the graph)."""
        if self.filter.has_command or self.stamped.active:
            return False
        waited = time.monotonic() - self.started_wall
        publisher = self.node.count_publishers(topics.CMD_VEL) + self.node.count_publishers(topics.CMD_VEL_STAMPED)
        return waited < (4 * STARTUP_WAIT_S if publisher else STARTUP_WAIT_S)

    def _waiting_for_odom(self, t: float) -> bool:
        """At start out of lock-step, with the guard: /odom does not yet cover the guard's window
        before the tick at ``t`` (STARTUP_WAIT_S, or up to 4x that while an /odom publisher is on
        the graph), so the first slewed command starts from the robot's mean speed. Why the whole
        window: on a loaded machine a selector restarted under a robot trotting at 0.42 m/s
        switched it to the walk for a second, most likely by slewing from its first few samples,
        which within a stride can lie below the trot's band (0.38 m/s)."""
        if not self.speed_guard or self.speeds.covers(self._guard_until(t)):
            return False
        waited = time.monotonic() - self.started_wall
        return waited < (4 * STARTUP_WAIT_S if self.node.count_publishers(topics.ODOM) else STARTUP_WAIT_S)

    def _seen_at(self, t: float) -> float | None:
        """The instant whose readings the learned tick at t observes: t itself on sim time (as in
        training, whatever has come since), the newest readings on the wall clock."""
        return t if self.sim_time else None

    def _tick(self, t: float) -> None:
        command = self.stamped.at(t)
        if command is None:
            command = self.filter.current(time.monotonic())
        if t < self._last_t:
            self.slew.reset()  # a restarted sim: time went back
            self.fsm.reset()
            if self.mode == "learned":
                self.decisions.reset()
        self._last_t = t
        if self.mode != "fixed" and not self.lockstep and self.current is None and (
                self._waiting_for_command() or self._waiting_for_odom(t)):
            return
        measured = self.speeds.mean(self._guard_until(t)) if self.speed_guard else None
        # The gait follows the slewed speed the policy is given, not the raw step; a selector
        # restarted under a moving robot slews from the robot's speed, not from standing (from
        # standing, Table 5 would switch a trotting robot to the walk).
        first = self.current is None
        command = self.slew.apply(command, t, start=measured if measured is not None else self.speeds.latest_speed)
        if first and not self.lockstep:
            self.log.info(f"t={t:.2f} s: first tick, v*={command[0]:.2f} m/s (measured "
                          f"{'-' if measured is None else f'{measured:.2f}'} m/s, waited "
                          f"{time.monotonic() - self.started_wall:.1f} s)")
        if self.mode == "fixed":
            cmd = self.fixed
        elif self.mode == "fsm":
            cmd = self.fsm.select(t, command[0], measured)
        elif self.inputs.ready(self._seen_at(t)):
            cmd = self.learned.select(self.inputs.observation(command, self._seen_at(t)), self.decisions)
            if self.inputs.decisions == 0:
                self.log.info(f"t={t:.2f} s: learned selector's first decision: {cmd.label}")
            self.inputs.decided(GAIT_NAMES.index(cmd.active_gait), cmd.frequency)
        else:
            self.log.warn("learned selector: waiting for /height_map and 0.5 s of /joint_states and /imu; "
                          "Table 5 meanwhile", throttle_duration_sec=5.0)
            cmd = fsm_select(command[0])
        if self.current is not None and (
            cmd.active_gait != self.current.active_gait or abs(cmd.frequency - self.current.frequency) > 1e-6
        ):
            self.switches += 1
            self.log.info(f"t={t:.2f} s: {self.current.label} -> {cmd.label} (v*={command[0]:.2f} m/s, measured "
                          f"{'-' if measured is None else f'{measured:.2f}'} m/s)")
        self.current = cmd
        self.pub.publish(gait_command_msg(cmd))
        if self.ticks % 25 == 0:
            self.pub_diag.publish(diagnostic(t, "multigait_selector", 0, "running", {
                "mode": self.mode, "gait": cmd.active_gait, "frequency": f"{cmd.frequency:.2f}",
                "switches": self.switches, "command_stale": self.filter.stale(time.monotonic())}))


PARAMS = {
    "mode": "auto",
    "gait": "trot",
    "frequency": 0.0,
    "period": 0.2,
    "policy_dir": "",
    "cmd_timeout": 1.0,
    "lockstep": False,
    "lockstep_wait_s": 2.0,
    "stamped_commands": False,
    "lockstep_wait_subscribers": 0,
    "speed_guard": True,
    "cmd_accel": CommandLimits.accel,
    "decision_filter": DEFAULT_DECISION_FILTER.label,
}


def main() -> int:
    return run_node("selector", SelectorNode, PARAMS)


if __name__ == "__main__":
    raise SystemExit(main())
