# Training configuration for the walk policy. Keys under env: map to
# multigait_control.training.env.EnvConfig; ppo: and runner: to the PPO settings.
# stages: the settings changed from an iteration on; together they are the recipe the
# committed policy was trained with, so one command replays it from scratch.
gait: walk
seed: 1
iterations: 1500
env:
  num_envs: 256
  nthread: 2
  vx_range: [0.0, 0.6]
  yaw_range: [-0.4, 0.4]
  freq_range: [0.8, 1.6]
  # The velocity kernel's weight must dominate the motion costs (joint speed, torque rate,
  # energy, foot slip: 1.1 in all), or a policy settles on one speed whatever the command.
  # The walk's commands are slow (0 to 0.6 m/s), so standing still errs by 0.3 m/s on
  # average; a sharper velocity kernel (beta 8, default 2) makes that error cost enough
  # that the policy leaves the standing optimum (with beta 2 it stood for 125 iterations).
  reward:
    alpha: {velocity: 4.0}
    beta: {velocity: 8.0}
stages:
  # energy beta 0.2 (default 1): at the CoT of 2 to 3 these policies reach, beta 1 gives
  # exp(-4) or less, a term with no gradient; 0.2 keeps it alive. Entropy 0.001 (default
  # 0.005): the action std sat near 1.0 and a quarter of the episodes ended in a fall.
  - from: 325
    set: {env.reward.beta.energy: 0.2, ppo.entropy_coef: 0.001}
  # swing and stance 1.0 (default 0.5): the walk then tracked 0.1-0.4 m/s within 0.13 m/s
  # RMSE, but its contact error was 0.34-0.42 (the feasibility threshold is 0.3).
  - from: 601
    set: {env.reward.alpha.swing: 1.0, env.reward.alpha.stance: 1.0}
  # swing beta 1/25^2 (default 1/40^2): at iteration 1027 the walk stood still for commands
  # up to 0.3 m/s (mean speed 0.01-0.14 m/s, contact error 0.23 = standing on all four
  # feet); standing on a foot that should swing now costs 0.76 of the swing kernel
  # instead of 0.43 (30 N), so stepping pays at low speed too.
  - from: 1027
    set: {env.reward.beta.swing: 0.0016}
  # swing and stance alpha 2.0: at iteration 1425 the walk tracked 0.38-0.5 m/s within
  # 0.1 m/s RMSE but with a contact error of 0.36-0.41 (threshold 0.3): it moved its feet
  # out of the walk's sequence; the phase terms now weigh half the velocity term.
  - from: 1445
    set: {env.reward.alpha.swing: 2.0, env.reward.alpha.stance: 2.0}
