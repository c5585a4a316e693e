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
    # swing and stance 1.0 (default 0.5) from iteration ~600 (3.7M steps): the walk then
    # tracked 0.1-0.4 m/s within 0.13 m/s RMSE but its contact error was 0.34-0.42 (the
    # feasibility threshold is 0.3): it did not keep to the phase.
    alpha: {velocity: 4.0, swing: 1.0, stance: 1.0}
    # energy beta 0.2 (default 1): at the CoT of 2 to 3 these policies reach, beta 1 gives
    # exp(-4) or less, a term with no gradient; 0.2 keeps it alive.
    beta: {velocity: 8.0, energy: 0.2}
ppo:
  # From iteration 325 (2.0M steps): with 0.005 the action std sat near 1.0 and a quarter
  # of the episodes ended in a fall; trot tracked better after the same change.
  entropy_coef: 0.001
