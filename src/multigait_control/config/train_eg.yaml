# Training configuration for the emergent-gait (EG) baseline of section 4.1 (Fu et al. 2021, as the
# paper describes it): `python -m multigait_control.training.train eg --export` writes policies/eg.pt.
# The same environment, domain randomisation (Table 2) and terrain curriculum (Table 3's trot
# column) as the gait policies, the same PPO and network, and the same reward except:
# - no gait phase input: env.obs.phase_input false removes the phase segment from the actor's
#   observation (core.observation); the critic keeps the env's trot clock, which no reward reads;
# - no gait schedule: the swing-force (eq. 13) and stance-velocity (eq. 14) terms are off, so no
#   footfall pattern is asked for and whatever gait minimises the energy term emerges;
# - the energy term (eq. 15, summed absolute joint powers) is the reward that shapes the gait, at
#   the trot's weight and kernel (a heavier one taught the trot to stand at fast commands).
# Commands over 0-2 m/s cover Table 7's 0.375, 0.9 and 1.5 m/s.
# The knee-free part of the gait policies' recipe (train_trot.yaml) holds here too: a thigh or
# the trunk on the ground ends the episode and the PD targets are free (pd.target_margin), so the
# baseline is not let run on its knees where ours may not; Table 3's slopes at half scale for
# 2,000 iterations, as the adopted trot (train_trot.yaml) was trained. The stride-filtered
# velocity stage is not taken over: its window is a gait period, which a policy without a gait
# has not got.
gait: trot
seed: 1
iterations: 2000
env:
  curriculum_slope_scale: 0.5
  num_envs: 256
  nthread: 2
  vx_range: [0.0, 2.0]
  yaw_range: [-0.5, 0.5]
  terminate_on_body_contact: true
  body_contact_calves: false
  pd: {target_margin: 2.5}
  obs:
    phase_input: false
  reward:
    alpha: {velocity: 4.0, energy: 1.0, jointvel: 1.0, swing: 0.0, stance: 0.0}
    beta: {velocity: 5.0, energy: 0.5, jointvel: 0.0030864}
model:
  encoder_bf16: false
ppo:
  entropy_coef: 0.001
runner:
  update_threads: 2
stages: []
