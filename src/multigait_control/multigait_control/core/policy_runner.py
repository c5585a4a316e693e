"""ROS-free policy runner: the gait policies named by the gait command, blended (eq. 5), with safety."""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from multigait_control.core.observation import ObservationBuilder, gravity_in_body, proprio_state
from multigait_control.core.phase import PhaseGenerator
from multigait_control.core.policy_file import LoadedPolicy, PolicyConfig, PolicyIncompatible, trained_target_margin
from multigait_msgs_py import robot
from multigait_msgs_py.codec import GaitCommand
from multigait_msgs_py.gait_table import GAIT_NAMES, THETA_PERIOD
from multigait_sim.pd import action_to_target


def hold_pose(q) -> np.ndarray:
    """Joint targets (12,) rad that hold the joints where they are measured, ``q`` (12,) rad:
    what the policy side sends when it cannot trust its own output, rather than jump to the
    nominal pose mid-stride. Clipped to the joint limits; a non-finite reading falls back to
    the nominal angle of that joint."""
    q = np.asarray(q, float)
    return np.clip(np.where(np.isfinite(q), q, robot.DEFAULT_JOINT_POS), robot.JOINT_LOWER, robot.JOINT_UPPER)


@dataclass
class TickResult:
    """What one policy tick produced: joint targets (12,) rad, the blended action (clipped to
    +- pd.action_clip as in training), the phase."""

    target: np.ndarray
    action: np.ndarray
    phase: np.ndarray
    swing: np.ndarray
    signal: np.ndarray
    safe: bool = False
    reason: str = ""
    standing: bool = False


class PolicyRunner:
    """Runs the gait policies named by the current gait command and blends them (eq. 5)."""

    def __init__(self, policies: dict[str, LoadedPolicy], config: PolicyConfig = PolicyConfig()):
        import torch

        # One intra-op thread: a 50 Hz single-sample MLP gains nothing from more, and
        # OpenMP's spinning worker threads would take a core from the 1 kHz sim.
        torch.set_num_threads(1)
        self.torch = torch
        self.policies = policies
        self.config = config
        # Per gait, how far beyond the joint range its targets may lie (multigait_sim.pd).
        self.margins = {g: trained_target_margin(p.metadata) for g, p in policies.items()}
        # The observation without the gait frequency; tick() inserts it for the policies trained with it.
        self.obs_builder = ObservationBuilder(1, replace(config.obs, frequency_input=False))
        self._freq_at = self.obs_builder.config.policy_dim
        self._any_frequency_input = any(p.frequency_input for p in policies.values())
        self.phase = None
        self.last_action = np.zeros((1, robot.NUM_JOINTS))
        self.started = False
        self.ticks = 0  # since the (re)start, for the start ramp
        # the cross-fade (config.switch_blend_s): the weights run at the last tick, those
        # the fade started from and goes to, and ticks since the change
        self._blend_ticks = int(round(config.switch_blend_s / config.control_dt))
        self._w_use = self._w_from = self._w_to = None
        self._k = 0
        # standing still (config.stand_after_s): ticks with a still command, whether the
        # runner stands, the targets the blend into the stance started from, ticks into it
        self._still_ticks = 0
        self.standing = False
        self._stand_w = 0.0  # the stance's share of the targets while fading into or out of it
        self._last_target = None

    def reset(self) -> None:
        self.started = False
        self.ticks = 0
        self.phase = None
        self.last_action[:] = 0.0
        self._w_use = None
        self._still_ticks = 0
        self.standing = False
        self._stand_w = 0.0
        self._last_target = None

    def _still(self, command: np.ndarray) -> bool:
        return bool(np.all(np.abs(np.asarray(command, float)) <= self.config.stand_command))

    def _stand_tick(self) -> TickResult:
        """One tick of standing: the nominal stance, the phase frozen, no policy run."""
        self._last_target = robot.DEFAULT_JOINT_POS.copy()
        return TickResult(self._last_target.copy(), np.zeros(robot.NUM_JOINTS), self.phase.phase()[0],
                          self.phase.swing()[0], self.phase.signal()[0], standing=True)

    def _fade_to_stance(self, target: np.ndarray) -> np.ndarray:
        """The policy's ``target`` (12,) cross-faded with the nominal stance: the stance's share
        rises over config.stand_blend_s once the command has been still for config.stand_after_s
        (the policy runs on, balancing, on the phase it keeps), falls back as fast when the
        command moves again, and at 1 the runner stands."""
        cfg = self.config
        if cfg.stand_after_s <= 0:
            return target
        step = cfg.control_dt / max(cfg.stand_blend_s, cfg.control_dt)
        fade_in = self._still_ticks * cfg.control_dt >= cfg.stand_after_s
        self._stand_w = min(1.0, self._stand_w + step) if fade_in else max(0.0, self._stand_w - step)
        if self._stand_w >= 1.0 - 1e-9:
            self.standing = True
        return target + self._stand_w * (robot.DEFAULT_JOINT_POS - target)

    def _leave_stand(self, s: np.ndarray) -> None:
        """Back to walking from the stance: a fresh observation history and last action (the
        policy did not run while standing) and the start ramp from the stance; the phase goes on."""
        self.standing = False
        self._stand_w = 0.0
        self.obs_builder.reset(np.array([0]), s)
        self.last_action[:] = 0.0
        self._ramp_from = self._last_target.copy()
        self.ticks = 0

    def blend_weights(self, commanded: np.ndarray) -> np.ndarray:
        """The gait weights (3,) to run this tick, given the ``commanded`` ones (3,) convex:
        the commanded ones, or after a change a linear cross-fade to them, over
        ``config.switch_blend_s``, from the weights run at the tick before the change
        (a change during a fade starts a new fade from where that one was)."""
        commanded = np.asarray(commanded, float)
        n = self._blend_ticks
        if self._w_use is None or n == 0:
            self._w_use, self._w_to, self._k = commanded.copy(), commanded.copy(), n + 1
        elif not np.array_equal(commanded, self._w_to):
            self._w_from, self._w_to, self._k = self._w_use, commanded.copy(), 0
        if self._k <= n:
            self._k += 1
            self._w_use = self._w_from + (self._k / (n + 1)) * (self._w_to - self._w_from)
        return self._w_use

    def tick(self, q: np.ndarray, qd: np.ndarray, quat_wxyz: np.ndarray, ang_vel_b: np.ndarray,
             command: np.ndarray, gait: GaitCommand) -> TickResult:
        """One 50 Hz step: observation -> weighted policies -> action clipped as in training ->
        clamped joint targets (to the joint
        range widened by the smallest target margin of the policies in the blend, so that no
        policy trained with clipped targets gets a target it never had).

        Args:
            q, qd: (12,) joint positions (rad) and velocities (rad/s), JOINT_NAMES order.
            quat_wxyz: (4,) base orientation; ang_vel_b: (3,) body angular velocity (rad/s).
            command: (3,) [v_x, v_y, omega_z] (m/s, m/s, rad/s).
            gait: the gait command in force.
        """
        cfg = self.config
        missing = [GAIT_NAMES[i] for i, w in enumerate(gait.weights) if w > 0 and GAIT_NAMES[i] not in self.policies]
        if missing:
            raise PolicyIncompatible(f"gait command asks for {missing} but no such policy is loaded")
        s = proprio_state(gravity_in_body(quat_wxyz[None]), ang_vel_b[None], q[None], qd[None], cfg.obs)
        if not self.started:
            self.obs_builder.reset(np.array([0]), s)
            self.phase = PhaseGenerator(1, gait.theta)
            self.started = True
            # The start ramp begins where the joints are (a standing robot, or the sim's crouched
            # safe stance), so a (re)start never jumps the targets.
            self._ramp_from = hold_pose(q)
        n_ramp = int(round(cfg.start_ramp_s / cfg.control_dt))
        self._still_ticks = self._still_ticks + 1 if self._still(command) else 0
        if self.standing:
            if self._still_ticks > 0:
                return self._stand_tick()
            self._leave_stand(s)
        signal = self.phase.signal()
        phi = self.phase.phase()
        swing = self.phase.swing()
        obs = self.obs_builder.build(s, np.asarray(command, float)[None], signal, self.last_action)
        x = self.torch.as_tensor(obs, dtype=self.torch.float32)
        k = self._freq_at
        x_freq = None
        if self._any_frequency_input:
            freq = self.torch.tensor([[1.0 / float(gait.theta[THETA_PERIOD])]])
            x_freq = self.torch.cat([x[:, :k], freq, x[:, k:]], dim=1)
        weights = self.blend_weights(gait.weights)
        action = np.zeros(robot.NUM_JOINTS)
        with self.torch.inference_mode():
            for i, w in enumerate(weights):
                if w > 0:
                    pol = self.policies[GAIT_NAMES[i]]
                    action += w * pol.module(x_freq if pol.frequency_input else x)[0].numpy().astype(float)
        self.phase.step(cfg.control_dt, gait.theta)
        if not np.all(np.isfinite(action)):
            self.last_action[:] = 0.0
            return TickResult(hold_pose(q), np.zeros(12), phi[0], swing[0], signal[0], True,
                              "policy output is not finite")
        margin = min(self.margins[GAIT_NAMES[i]] for i, w in enumerate(weights) if w > 0)
        # Clipped as in training, which also fed the clipped action back as the next observation's.
        action, target = action_to_target(action, cfg.pd, margin)
        self.last_action[0] = action
        self.ticks += 1
        if self.ticks <= n_ramp:
            target = self._ramp_from + self.ticks / n_ramp * (target - self._ramp_from)
        target = self._fade_to_stance(target)
        self._last_target = target
        return TickResult(target, action, phi[0], swing[0], signal[0], standing=self.standing)
