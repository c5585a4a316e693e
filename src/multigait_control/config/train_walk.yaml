# Training configuration for the walk policy (see train_trot.yaml for the keys).
#
# Recipe 2 (issue 8): the corrected joint model with the full setup, from scratch; the
# first recipe's final reward settings from iteration 0 (velocity alpha 4, entropy
# 0.001, swing and stance alpha 2 with the sharper swing kernel 1/25^2 for the
# four-beat contact sequence), energy alpha 1.0 and beta 0.5 as for the trot (steepest
# slope at CoT 1.0). Velocity beta 12 (first recipe 8): that walk "tracked" 0.1-0.3 m/s
# commands by marching in place at 0.02-0.15 m/s within the paper's 0.3 m/s threshold;
# at beta 8 a 0.15 m/s shortfall cost 16 % of the velocity kernel, at 12 it costs 24 %,
# more than a stride's energy term can give back at these speeds.
#
# Recipe 3 (issue 8, the committed walk until 2026-12-22): recipe 2 plus, from iteration 0, jointvel (eq. 17) alpha 0.5
# and beta 1/288 (steepest at 12 rad/s; the trot's alpha 1.0 with the walk's beta 1/98 held
# the 0.8 Hz walk under 0.28 m/s: runs/ablation/walk_jointvel) and the bfloat16 encoder, which
# the run switched off at iteration 599 when it moved to a CPU without native bfloat16 (the
# stage below replays that). 2,000 iterations: CoT_avg 1.18 / 1.44 at 0.8 / 1.6 Hz (recipe 2:
# 1.28 / 1.57), ranges 0.0-0.6 / 0.0-0.9 m/s (0.0-0.5 / 0.0-0.8), RMSE at 0.375 m/s 0.138 /
# 0.080 (0.110 / 0.086); the 0.8 Hz walk falls short of commands above 0.3 m/s (75 % at 0.5).
#
# Recipe 3 fine-tuned (committed for a few hours on 2026-12-22, runs/ablation/walk_vfilter_critic):
# from recipe 3's 2,000, eq. 10's error on the stride-filtered velocity at beta 40 to 3,495 gave
# item 4 (94-110 % of 0.2-0.5 m/s at 0.8 Hz) at CoT_avg 1.14 / 1.45, overshooting at 1.6 Hz.
#
# The committed walk (this file, since 2026-12-22): the knee-free walk (results/ablation/
# walk_knee_free: a thigh or the trunk on the ground ends the episode, free PD targets,
# env.pd.target_margin 2.5, the history encoder in float32) trained from scratch to 2,000, then
# the same fine-tune (the stage at 2,000: the stride-filtered velocity, one gait period, whose
# state the critic sees, at velocity beta 40) to 3,000 (runs/ablation/walk_kf_ft, stopped
# at 3,091). At 2,000 it ran 65-79 % of 0.2-0.6 m/s at 0.8 Hz at CoT_avg 0.63 / 0.89; at 3,000
# 87-109 % of 0.2-0.6 m/s, CoT_avg 0.59 / 0.75, no body contact at any feasible command. Handed a
# trotting robot at once it falls (2 in 22 handoffs over a trot stride; 7 at 2,800), so the
# runner's cross-fade of the gait weights (PolicyConfig.switch_blend_s) is 0.3 s by default.
gait: walk
seed: 1
iterations: 3000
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
