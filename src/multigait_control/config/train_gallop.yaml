# Training configuration for the gallop policy: the committed gallop's whole recipe, replayed
# from scratch by `python -m multigait_control.training.train gallop` (keys: see train_trot.yaml).
#
# Why these settings (measurements: docs/experiments/):
# - swing and stance alpha 1.0: 0.5 left the 2.0 Hz gallop without its contact sequence (error
#   0.31-0.49); 1.5 gave it a range but cost the 3.2 Hz tracking.
# - velocity beta 3: 2 left the RMSE at 1.5 m/s at 0.11 (target 0.08); 5 cost range and CoT.
# - jointvel alpha 1.0, beta 1/800: steepest at 20 rad/s, the gallop's joint speed in training
#   (why the term: train_trot.yaml).
# - command curriculum from 0.6 m/s, error threshold 0.5 m/s: at 0.35 the range had not risen past
#   1.3 m/s in 1,100 iterations (the episode speed error on the curriculum terrain sat at
#   0.34-0.42). command_curriculum_episodes 0 keeps the rule the committed run trained under.
# - bfloat16 encoder to 2,000, then float32: the run's own history, kept so that this file replays
# - knee-free from iteration 0 (adopted 2026-12-22, issue 29; run runs/gallop, 3,000 iterations): a
#   thigh, a calf or the trunk on the ground ends the episode, and the PD targets are free
#   (pd.target_margin 2.5). The previous gallop had body contact at every command (in the history
#   at 76c5574). Half of the episodes at 2.0 Hz from iteration 0 (env.freq_low_share 0.5), the
#   encoder in float32, the pooled command curriculum (256 episodes per decision).
# - the stage at 1,714, Table 3's slopes in full (curriculum_slope_scale 0.5 -> 1.0) and nothing
#   else. The run is a fork: runs/gallop_kf went on from 1,714 under the walk's stage at 2,000 (the
#   stride-filtered velocity with beta 3 -> 10, and the slopes), after which it ran 1.0-1.1 m/s at
#   every command; from 1,714 with the slopes alone the gallop kept following its command and its
#   shortfall shrank (3.2 Hz range 0.8-1.5 m/s at 1,714, 0.8-2.4 at 3,000;
#   docs/experiments/2026-12-22-gallop-filtered-velocity-stage.md). The 1,714 checkpoint the fork
#   began from is in the history (4e3ba64:runs/gallop_kf/latest.pt); this file replays both parts.
# - 3,000 iterations: planned to 2,700, extended at 2,376 when a sweep at 2,350 was still improving.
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
