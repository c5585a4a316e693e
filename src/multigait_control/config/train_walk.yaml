# Training configuration for the walk policy: the committed walk's whole recipe, replayed from
# scratch by `python -m multigait_control.training.train walk` (keys: see train_trot.yaml).
#
# Why these settings (measurements: docs/experiments/):
# - velocity beta 12: at beta 8 a walk "tracked" 0.1-0.3 m/s commands by marching in place within
#   the paper's 0.3 m/s threshold; at 12 a 0.15 m/s shortfall costs 24 % of the velocity kernel,
#   more than a stride's energy term can give back at these speeds.
# - swing and stance alpha 2 with the sharper swing kernel (beta 1/25^2): the four-beat contact
#   sequence. Energy alpha 1.0 and beta 0.5 as for the trot (steepest slope at CoT 1.0).
# - jointvel alpha 0.5, beta 1/288 (steepest at 12 rad/s): the trot's alpha 1.0 with a steeper beta
#   held the 0.8 Hz walk under 0.28 m/s.
# - terminate_on_body_contact, pd.target_margin 2.5: without them the walk carried weight on its
#   knees a third of the time and asked for knee targets past the calf's stop, which the clip to
#   the joint range turned into a cap on knee torque.
# - encoder in float32: bfloat16 is emulated, 5x slower, on a CPU without native support.
# - the stage at 2,000 (eq. 10's error on the velocity low-passed over one gait period, whose state
#   the critic sees, at velocity beta 40): the unfiltered walk ran 65-79 % of its 0.8 Hz commands,
#   its reward's optimum; the fine-tune brings it to 87-109 % at a lower CoT_avg.
# - 3,000 iterations: at 2,800 the 1.6 Hz range was 0-0.8 m/s against 0-0.9 and CoT_avg 0.61 / 0.81
#   against 0.59 / 0.75.
gait: walk
seed: 1
iterations: 3000
env:
  curriculum_slope_scale: 0.5   # the slope tiles these policies trained on (half of Table 3)
  num_envs: 256
  nthread: 2
  vx_range: [0.0, 0.6]
  yaw_range: [-0.4, 0.4]
  freq_range: [0.8, 1.6]
  terminate_on_body_contact: true
  pd: {target_margin: 2.5}
  reward:
    alpha: {velocity: 4.0, energy: 1.0, swing: 2.0, stance: 2.0, jointvel: 0.5}
    beta: {velocity: 12.0, energy: 0.5, swing: 0.0016, jointvel: 0.0034722}
model:
  encoder_bf16: false
ppo:
  entropy_coef: 0.001
runner:
  update_threads: 2
stages:
  - {from: 2000, set: {env.reward.velocity_filter_periods: 1.0, env.reward.beta.velocity: 40}}
