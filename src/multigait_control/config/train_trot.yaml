# Training configuration for the trot policy. Keys under env: map to
# multigait_control.training.env.EnvConfig; ppo: and runner: to the PPO settings.
# stages: the settings changed from an iteration on; together they are the recipe the
# committed policy was trained with, so one command replays it from scratch.
gait: trot
seed: 1
iterations: 1500
env:
  num_envs: 256
  nthread: 2
  vx_range: [0.0, 1.6]
  yaw_range: [-0.5, 0.5]
  freq_range: [1.2, 2.4]
stages:
  # The velocity kernel's weight must dominate the motion costs (joint speed, torque rate,
  # energy, foot slip: 1.1 in all), or a policy settles on one speed whatever the command.
  - from: 400
    set: {env.reward.alpha.velocity: 4.0}
  # With entropy 0.005 the action std kept growing (1.0 -> 1.08) while the speed error sat
  # at 0.40 m/s.
  - from: 850
    set: {ppo.entropy_coef: 0.001}
  # energy beta 0.2 (default 1): at the CoT of 2 to 3 these policies reach, beta 1 gives
  # exp(-4) or less, a term with no gradient; 0.2 keeps it alive.
  - from: 1375
    set: {env.reward.beta.energy: 0.2}
  # energy alpha 1.0 (default 0.3): with range and tracking targets met at iteration 1584,
  # the CoT (2.6 / 3.0 against the paper's 0.69 / 0.60) is what is left; at 0.3 the energy
  # term weighed too little against the velocity term (alpha 4) to move it.
  - from: 1584
    set: {env.reward.alpha.energy: 1.0}
  # velocity beta 5 (default 2): at 1.2 Hz the trot's mean speed matched 0.375 m/s (0.36)
  # but its RMSE there was 0.11 (target 0.10), most of it speed swing within the stride;
  # with beta 2 a 0.1 m/s error costs 2 % of the velocity kernel, too flat to act on.
  # By 3000 (committed): RMSE at 0.375 m/s 0.11 -> 0.093 (1.2 Hz), 2.4 Hz range to 2.5 m/s,
  # CoT_avg 1.87 / 2.37 -> 1.97 / 2.44.
  - from: 2731
    set: {env.reward.beta.velocity: 5.0}
