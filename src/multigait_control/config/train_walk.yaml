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
gait: walk
seed: 1
iterations: 2000
env:
  num_envs: 256
  nthread: 2
  vx_range: [0.0, 0.6]
  yaw_range: [-0.4, 0.4]
  freq_range: [0.8, 1.6]
  reward:
    alpha: {velocity: 4.0, energy: 1.0, swing: 2.0, stance: 2.0}
    beta: {velocity: 12.0, energy: 0.5, swing: 0.0016}
ppo:
  entropy_coef: 0.001
runner:
  update_threads: 2
stages: []
