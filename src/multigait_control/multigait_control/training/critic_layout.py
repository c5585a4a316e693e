"""The critic's observation, in order (GaitEnv._compute_obs builds it):

    [s_clean (30), command, phase, last action (CRITIC_SHARED_DIM), PRIVILEGED_LAYOUT,
     REWARD_STATE_LAYOUT (with ``reward.velocity_filter_periods`` > 0),
     gait frequency (1, Hz, with ``obs.frequency_input``)]

The optional segments come last, so a checkpoint trained without them is widened on load
(training.model.widen_critic_inputs) instead of retrained.
"""

from __future__ import annotations

from multigait_control.core.observation import ACTION_DIM, COMMAND_DIM, PHASE_DIM

#: The critic's privileged segments after its clean state and the shared segments, in order
#: (name, size): body-frame linear velocity (m/s, x 2), foot contacts (0/1), trunk height
#: minus its target (m), and the randomised payload (kg / 4), friction (- 1), motor
#: strength (- 1) and PD factor (- 1).
PRIVILEGED_LAYOUT: tuple[tuple[str, int], ...] = (
    ("base_lin_vel", 3), ("foot_contact", 4), ("height_error", 1),
    ("payload", 1), ("friction", 1), ("motor_strength", 1), ("pd_factor", 1),
)
PRIVILEGED_DIM = sum(n for _, n in PRIVILEGED_LAYOUT)
#: Appended to the critic's observation when ``reward.velocity_filter_periods`` > 0: the
#: filter's state, (v_x, v_y) (m/s) and yaw rate (rad/s). The filtered reward depends on a
#: stride of history that the other inputs do not hold; without it the critic cannot value
#: what an action adds to the filtered speed beyond GAE's horizon (1 / (1 - gamma lambda):
#: 18 steps at 0.995 and 0.95, where a 0.8 Hz stride is 62).
REWARD_STATE_LAYOUT: tuple[tuple[str, int], ...] = (("velocity_filter", 3),)
REWARD_STATE_DIM = sum(n for _, n in REWARD_STATE_LAYOUT)
#: The actor's command, phase and last action, which the critic sees too (after its clean state).
CRITIC_SHARED_DIM = COMMAND_DIM + PHASE_DIM + ACTION_DIM
