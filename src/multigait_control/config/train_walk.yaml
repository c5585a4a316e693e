gait: walk
seed: 1
iterations: 1500
env:
  num_envs: 256
  nthread: 2
  vx_range: [0.0, 0.6]
  yaw_range: [-0.4, 0.4]
  freq_range: [0.8, 1.6]
