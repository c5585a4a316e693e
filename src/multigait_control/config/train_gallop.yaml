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
  # The velocity kernel's weight must dominate the motion costs (joint speed, torque rate,
  # energy, foot slip: 1.1 in all), or a policy settles on one speed whatever the command.
  reward:
    alpha: {velocity: 4.0}
    # energy beta 0.2 (default 1): at the CoT of 2 to 3 these policies reach, beta 1 gives
    # exp(-4) or less, a term with no gradient; 0.2 keeps it alive.
    beta: {energy: 0.2}
ppo:
  # From iteration 600 (3.7M steps): with 0.005 the action std grew past 1.06 while the
  # speed error sat near 0.5 m/s; trot tracked better after the same change.
  entropy_coef: 0.001
