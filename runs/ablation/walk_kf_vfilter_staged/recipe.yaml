# Ablation (issue 8, item 4), 2026-12-21: recipe 3's walk without its knees (as
# results/ablation/walk_knee_free: body contact ends the episode, free PD targets, float32
# encoder) and with eq. 10's error on the stride-filtered velocity (one gait period). The
# velocity kernel starts at the recipe's beta 12 (x* 0.20 m/s) and sharpens to 40 (x* 0.11)
# at iteration 1,000: at beta 40 from iteration 0 (runs/ablation/walk_knee_free_vfilter) the
# kernel paid next to nothing for commands the young policy missed by 0.3 m/s or more, and at
# 1,125 iterations it ran 24 % of 0.3 m/s at 0.8 Hz. evaluation.overcommand found that the
# filtered error at beta 40 pays most for reaching the command (results/ablation/walk_vfilter).
gait: walk
seed: 1
iterations: 2000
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
    velocity_filter_periods: 1.0
model:
  encoder_bf16: false
ppo:
  entropy_coef: 0.001
runner:
  update_threads: 2
stages:
  - {from: 1000, set: {env.reward.beta.velocity: 40.0}}
