# Fork of train_gallop_kf.yaml at iteration 1,714 (issue 29): runs/gallop_kf's stage at 2,000
# (stride-filtered velocity, velocity beta 3 -> 10, Table 3's slopes in full) made the gallop run
# about 1.0-1.1 m/s at every command (docs/experiments/2026-12-22-gallop-filtered-velocity-stage.md).
# This run takes only the slopes, from the checkpoint before that stage (committed in 4e3ba64):
# the Table 3 curriculum as specified, and the experiment that separates the slopes from the
# velocity kernel. Before the fork, over-commanding the 1,714 gallop by 1.3-1.5x earned more reward
# against the true command at 1.5-2.5 m/s (experiments.overcommand, flat): its shortfall is short of
# its reward's optimum, so the reward is unchanged.
# Everything below the fork point replays train_gallop_kf.yaml. The run was planned to 2,700 and
# extended to 3,000 at 2,376: an interim sweep at 2,350 (quick, 12 s) had its 3.2 Hz range at
# 0.6-1.8 m/s and RMSE at 1.5 m/s at 0.17, against 0.8-1.5 and 0.29 at 1,714, still improving.
# Candidate gallop recipe (issue 29): the committed walk's recipe on the gallop. It replaces
# train_gallop.yaml only if its policy beats the committed gallop on the measured table.
# - Knee-free from iteration 0: a thigh, a calf or the trunk on the ground ends the episode (the
#   committed gallop has body contact at every command), free PD targets (target_margin 2.5).
# - Half of the episodes at 2.0 Hz exactly from iteration 0 (env.freq_low_share 0.5, the committed
#   gallop's stage from 2,000, which gave the 2.0 Hz gallop its range), the encoder in float32,
#   and the default command curriculum (256 episodes pooled per decision, which took
#   runs/ablation/gallop_pooled's range to 3.0 m/s) with the 0.5 m/s error threshold.
# - From 2,000: the stride-filtered velocity error, velocity beta tripled (3 -> 10), against the
#   committed gallop's overshoot (1.35-1.5 m/s for 1.2 m/s at 2.4 Hz).
# - Slopes: the run began on the curriculum's half-grade slope tiles (curriculum_slope_scale 0.5,
#   as every earlier policy); Table 3's inclination (scale 1) from the stage at 2,000.
gait: gallop
seed: 1
iterations: 3000
env:
  curriculum_slope_scale: 0.5
  num_envs: 256
  nthread: 2
  vx_range: [0.6, 3.0]
  yaw_range: [-0.4, 0.4]
  zero_command_prob: 0.0
  freq_range: [2.0, 3.2]
  freq_low_share: 0.5
  command_curriculum: true
  command_curriculum_start: 0.6
  command_curriculum_error: 0.5
  terminate_on_body_contact: true
  body_contact_calves: true
  pd: {target_margin: 2.5}
  reward:
    alpha: {velocity: 4.0, energy: 1.0, swing: 1.0, stance: 1.0, jointvel: 1.0}
    beta: {velocity: 3.0, energy: 0.5, jointvel: 0.00125}
model:
  encoder_bf16: false
ppo:
  entropy_coef: 0.001
runner:
  update_threads: 2
stages:
  - {from: 1714, set: {env.curriculum_slope_scale: 1.0}}
