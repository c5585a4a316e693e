# Ablation (issue 8, items 4 and CoT), 2026-12-22: the knee-free walk (results/ablation/walk_knee_free:
# body contact ends the episode, free PD targets, float32 encoder; CoT_avg 0.70 / 0.86 but 61-96 % of
# the command at 0.8 Hz) trained again from scratch, then, from the stage at 2,000, the committed
# walk's fine-tune: eq. 10's error on the stride-filtered velocity (one gait period, its state seen
# by the critic) at velocity beta 40. The committed walk got item 4 from that fine-tune on recipe 3
# (66-76 % -> 94-110 % of 0.2-0.5 m/s at 0.8 Hz, CoT_avg +7-9 %); does it do the same here?
gait: walk
seed: 1
iterations: 3200
env:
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
