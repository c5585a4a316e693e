# Training configuration for the trot policy. Keys under env: map to
# multigait_control.training.env.EnvConfig; ppo: and runner: to the PPO settings.
# stages: the settings changed from an iteration on; together they are the recipe the
# committed policy was trained with, so one command replays it from scratch.
#
# Recipe 2 (issue 8): the corrected joint model (multigait_sim.dynamics: no passive
# damping, no friction loss, armature 0.01) with the full setup (Table 1 sizes, Table 2
# randomisation, Table 3 curriculum), from scratch. The reward settings that the first
# recipe reached by stages are in force from iteration 0:
# - velocity alpha 4 (the tracking term must dominate the motion costs, which sum to 1.1
#   at their maxima, or a policy settles on one speed whatever the command) and beta 5
#   (with beta 2 a 0.1 m/s error costs 2 % of the kernel: too flat to act on);
# - entropy 0.001 (at 0.005 the first recipe's action std grew to 1.08 and stayed);
# - energy alpha 1.0 and beta 0.5: the kernel alpha exp(-beta CoT^2) has its steepest
#   slope at CoT = 1/sqrt(2 beta) = 1.0, between the CoT of early training (about 2) and
#   the paper's 0.45-0.7, and keeps 84 % of that slope at 0.6 and 27 % at 2.0 (beta 0.2,
#   the first recipe's, peaks at 1.6 and has half the slope at 0.6; beta 1 has 4 % of
#   its peak slope left at 2.0).
#
# Recipe 3 (issue 8, this file): recipe 2 plus two changes, from iteration 0.
# - jointvel (eq. 17) alpha 1.0 and beta 1/324 (was 0.15 and 1/900): the PD's kd q_dot^2
#   component is 60-80 % of the recipe-2 trot's joint power at 0.6 m/s and above, and it grows
#   with ||q_dot||^2, the argument of this kernel; the old kernel was steepest at 21 rad/s
#   and worth 2 % of the reward while the trot ran at 13-15 rad/s (evaluation.training_power);
#   1/324 puts the steepest slope at 12.7 rad/s. Against the same recipe without it (same
#   seed, 2,000 iterations each, runs/ablation/trot_recipe2_bf16): CoT_avg 0.92 / 1.28 at
#   1.2 / 2.4 Hz against 1.72 / 1.44 (recipe 2's committed run: 1.47 / 1.58), 1.2 Hz range
#   0.1-1.2 m/s against 0.0-0.5 (committed 0.0-1.0), RMSE at 0.375 m/s 0.115 / 0.139
#   against 0.086 / 0.131.
# - model.encoder_bf16 false: the history encoder in float32. The first recipe-3 run had it in
#   bfloat16 (throughput, issue 9; runs/ablation/trot_r3_bf16): against that run, the same seed
#   in float32 (runs/trot, committed) has the 1.2 Hz range 0.2-1.3 m/s against 0.1-1.2, RMSE at
#   0.375 m/s 0.092 / 0.056 against 0.115 / 0.139 and at 0.9 m/s (2.4 Hz) 0.074 against 0.150,
#   CoT_avg 1.02 / 1.17 against 0.92 / 1.28; on a CPU without native bfloat16 it is also 5x faster.
gait: trot
seed: 1
iterations: 2000
env:
  num_envs: 256
  nthread: 2
  vx_range: [0.0, 1.6]
  yaw_range: [-0.5, 0.5]
  freq_range: [1.2, 2.4]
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
