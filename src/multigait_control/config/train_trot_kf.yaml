# Candidate trot recipe (issue 29): the committed walk's recipe on the trot. It replaces
# train_trot.yaml only if its policy beats the committed trot on the measured table.
# - Knee-free from iteration 0, exactly as the walk: a thigh or the trunk on the ground ends the
#   episode, and the PD targets are free (target_margin 2.5). Not the calves: ending episodes on
#   a calf too (runs/trot_kf, stopped at 1,115) taught the trot to stand still (at 1,050 it ran
#   0.00 m/s for 0.9-1.8 m/s commands, 0.11-0.15 below), while the same recipe without the calves
#   tracked (speed error 0.54 against 0.72 m/s at 700). The sweeps count the calves anyway.
# - From 2,000: eq. 10's error on the stride-filtered velocity (one gait period), whose state the
#   critic sees, with velocity beta tripled (5 -> 15, the walk went 12 -> 40): the knee-free trot
#   without it overshot at 2.4 Hz (1.12 m/s at 0.9) and fell short at 1.2 Hz (0.72 at 1.0).
# Rewards otherwise those of train_trot.yaml; the history encoder in float32.
# Slopes: the run began on the curriculum's half-grade slope tiles (curriculum_slope_scale 0.5, as
# every earlier policy); Table 3's inclination (scale 1) from the stage at 2,000.
gait: trot
seed: 1
iterations: 3000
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
stages:
  - {from: 2000, set: {env.reward.velocity_filter_periods: 1.0, env.curriculum_slope_scale: 1.0, env.reward.beta.velocity: 15}}
