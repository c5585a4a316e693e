# Training configuration for the trot policy: the committed trot's whole recipe, replayed from
# scratch by `python -m multigait_control.training.train trot`. Keys under env: map to
# multigait_control.training.env.EnvConfig; model:, ppo: and runner: to the network and PPO
# settings; stages: the settings changed from an iteration on, each with its reason.
#
# Why these settings (measurements: docs/experiments/):
# - velocity alpha 4: the tracking term must dominate the motion costs, which sum to 1.1 at their
#   maxima, or a policy settles on one speed whatever the command; beta 5: with beta 2 a 0.1 m/s
#   error costs 2 % of the kernel, too flat to act on.
# - entropy 0.001: at 0.005 the action std grew to 1.08 and stayed.
# - energy alpha 1.0, beta 0.5: the kernel alpha exp(-beta CoT^2) is steepest at CoT 1/sqrt(2 beta)
#   = 1.0, between early training's CoT (about 2) and the paper's 0.45-0.7, and keeps 84 % of that
#   slope at 0.6 and 27 % at 2.0. A heavier energy weight teaches the trot to stand at fast
#   commands, where eq. 15's CoT is near zero.
# - jointvel (eq. 17) alpha 1.0, beta 1/324 (steepest at 12.7 rad/s, the trot's joint speed): the
#   PD's kd q_dot^2 is 60-80 % of the joint power and grows with ||q_dot||^2; without the term the
#   same seed had CoT_avg 1.72 / 1.44 against 0.92 / 1.28.
# - encoder in float32: against the same seed in bfloat16, the 1.2 Hz range 0.2-1.3 against 0.1-1.2
#   m/s and the better RMSE; bfloat16 is also 5x slower on a CPU without native support.
# - knee-free from iteration 0 (adopted 2026-12-22, issue 29; run runs/trot, 2,000 iterations of
#   runs/trot_kf2): a thigh or the trunk on the ground ends the episode, and the PD targets are free
#   (pd.target_margin 2.5), as the walk. Not the calves: ending episodes on a calf too (runs/trot_kf,
#   stopped at 1,115) taught the trot to stand still (0.00 m/s for 0.9-1.8 m/s commands at 1,050).
#   The sweeps count the calves anyway. The previous trot (body contact above 0.7 m/s at 1.2 Hz
#   and 1.0 m/s at 2.4 Hz) is in the history at 76c5574.
# - 2,000 iterations and no stage: runs/trot_kf2 went on to 3,000 under the walk's stage (the
#   stride-filtered velocity with beta 5 -> 15, Table 3's slopes in full), and came out worse on
#   every row of the sweep (2.4 Hz range 0.0-0.6 m/s against 0.3-0.9, CoT_avg 1.33 against 0.99,
#   0.15 m/s of drift at a zero command at 1.2 Hz; docs/experiments/2026-12-22-gallop-filtered-velocity-stage.md).
# - Slopes: Table 3's tiles at half grade (curriculum_slope_scale 0.5), as every earlier policy.
gait: trot
seed: 1
iterations: 2000
env:
  curriculum_slope_scale: 0.5
  num_envs: 256
  nthread: 2
  vx_range: [0.0, 1.6]
  yaw_range: [-0.5, 0.5]
  freq_range: [1.2, 2.4]
  terminate_on_body_contact: true
  body_contact_calves: false
  pd: {target_margin: 2.5}
  reward:
    alpha: {velocity: 4.0, energy: 1.0, jointvel: 1.0}
    beta: {velocity: 5.0, energy: 0.5, jointvel: 0.0030864}
model:
  encoder_bf16: false
ppo:
  entropy_coef: 0.001
runner:
  update_threads: 2
stages: []
