# Training configuration for the gallop policy. Keys under env: map to
# multigait_control.training.env.EnvConfig; ppo: and runner: to the PPO settings.
# stages: the settings changed from an iteration on; together they are the recipe the
# committed policy was trained with, so one command replays it from scratch.
gait: gallop
seed: 1
iterations: 1500
env:
  num_envs: 256
  nthread: 2
  vx_range: [0.6, 3.0]
  yaw_range: [-0.4, 0.4]
  zero_command_prob: 0.0
  freq_range: [2.0, 3.2]
  # From standstill the gallop's speed error (about 1.8 m/s) is beyond the velocity
  # kernel's reach, so the command range opens up as tracking improves.
  command_curriculum: true
  command_curriculum_start: 0.6
stages:
  # The velocity kernel's weight must dominate the motion costs (joint speed, torque rate,
  # energy, foot slip: 1.1 in all), or a policy settles on one speed whatever the command.
  - from: 125
    set: {env.reward.alpha.velocity: 4.0}
  # energy beta 0.2 (default 1): at the CoT of 2 to 3 these policies reach, beta 1 gives
  # exp(-4) or less, a term with no gradient; 0.2 keeps it alive. Entropy 0.001 (default
  # 0.005): the action std grew past 1.06 while the speed error sat near 0.5 m/s.
  - from: 600
    set: {env.reward.beta.energy: 0.2, ppo.entropy_coef: 0.001}
  # entropy 0 (was 0.001): from iteration 1500 to 2217 the action std only fell from 0.95
  # to 0.91 while the speed error sat at 0.42-0.45 m/s. (The one fall per 40 s run seen
  # then was the evaluation's ground edge, since fixed.) Not in the committed policy
  # (2217): by 2493 the std was 0.86, 3.2 Hz RMSE 0.14/0.12/0.11, CoT 3.43 against 3.21.
  - from: 2217
    set: {ppo.entropy_coef: 0.0}
  # swing and stance alpha 1.5 (default 0.5), swing beta 1/25^2 (default 1/40^2): at 2.0 Hz
  # (one foot in stance at a time, 0.125 s each) the gallop kept 20-45 % of its scheduled
  # swing on the ground, contact error 0.31-0.49 at every command, so no feasible range.
  - from: 2493
    set: {env.reward.alpha.swing: 1.5, env.reward.alpha.stance: 1.5, env.reward.beta.swing: 0.0016}
  # Not in the committed policy (2217): 2.0 Hz gained a range (0.9-1.7 m/s at 2800, 0.9-1.6
  # at 3100, contact error 0.27-0.30), but 3.2 Hz lost its top (0.375-2.2 at 2800, 0.3-2.3 at
  # 3100, against 0.6-2.8: the speed falls short, 2.16 m/s at a 2.5 command) and its CoT_avg
  # rose to 3.56 / 3.96 (committed 3.21).
  # velocity beta 5 (default 2), as for the trot from 2731: at 3100 the gallop fell short of
  # fast commands (3.2 Hz RMSE 0.13 at 1.5 m/s, range to 2.3 m/s).
  - from: 3100
    set: {env.reward.beta.velocity: 5.0}
  # Not in the committed policy either: at 3400, 3.2 Hz 0.3-2.7 m/s, RMSE 0.14 / 0.10 / 0.15,
  # CoT_avg 3.78; 2.0 Hz 0.9-1.6 m/s, CoT_avg 2.96.
