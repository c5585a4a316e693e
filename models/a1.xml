<!--
  Unitree A1, written for multigait from shared/robot/a1_facts.md.
  Primitive collision geoms only. Leg order FR, FL, RR, RL; per leg hip (about x),
  thigh (about y), calf (about y). Frames follow REP-103 (x forward, y left, z up).

  The actuators are MuJoCo position servos, so the PD law
      tau = clip(kp (q* - q) - kd q_dot, -tau_max, tau_max)
  is evaluated by the physics engine at every physics step (1 kHz at the default
  timestep). kp and kd below are placeholders: multigait_sim.pd.apply_pd_gains
  writes the configured (and, in training, randomised) gains into the model.
  Collision filtering: robot geoms are contype 2 / conaffinity 1 and world geoms
  contype 1 / conaffinity 2, so the robot collides with the world but not itself.
-->
<mujoco model="a1">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="implicitfast" cone="pyramidal" impratio="1"/>

  <default>
    <default class="a1">
      <!-- Passive joint dynamics: the paper's simulator (no damping, no friction loss) and a
           small armature. multigait_sim.dynamics.JointDynamics is the source: the sim,
           training and evaluation write its values into the model after loading. -->
      <joint armature="0.01" damping="0" frictionloss="0"/>
      <geom contype="2" conaffinity="1" friction="1.0 0.005 0.0001" condim="3"
            rgba="0.25 0.25 0.28 1"/>
      <position kp="20" kv="0.5" forcerange="-33.5 33.5"/>
      <default class="hip">
        <joint axis="1 0 0" range="-0.802851 0.802851"/>
        <position ctrlrange="-0.802851 0.802851"/>
      </default>
      <default class="thigh">
        <joint axis="0 1 0" range="-1.0472 4.18879"/>
        <position ctrlrange="-1.0472 4.18879"/>
      </default>
      <default class="calf">
        <joint axis="0 1 0" range="-2.69653 -0.916298"/>
        <position ctrlrange="-2.69653 -0.916298"/>
      </default>
      <default class="foot">
        <geom type="sphere" size="0.02" condim="3" priority="1" friction="1.0 0.005 0.0001"
              rgba="0.1 0.1 0.1 1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="trunk" pos="0 0 0.32" childclass="a1">
      <freejoint name="root"/>
      <inertial pos="0 0.0041 -0.0005" mass="4.713"
                fullinertia="0.0158533 0.0377999 0.0456542 -3.66e-05 -6.11e-05 -2.75e-05"/>
      <geom name="trunk" type="box" size="0.125 0.04 0.057" rgba="0.8 0.45 0.1 1"/>
      <site name="trunk_zone" type="box" size="0.135 0.05 0.067" rgba="0 0 0 0"/>
      <site name="imu" pos="0 0 0" size="0.01"/>

      <body name="FR_hip" pos="0.183 -0.047 0">
        <inertial pos="-0.003311 -0.000635 3.1e-05" mass="0.696"
                  diaginertia="0.000807752 0.00055293 0.000468983"/>
        <joint name="FR_hip_joint" class="hip"/>
        <geom name="FR_hip" type="cylinder" size="0.046 0.02" zaxis="0 1 0" contype="0" conaffinity="0"/>
        <body name="FR_thigh" pos="0 -0.08505 0">
          <inertial pos="-0.003237 -0.022327 -0.027326" mass="1.013"
                    diaginertia="0.00555739 0.00513936 0.00133944"/>
          <joint name="FR_thigh_joint" class="thigh"/>
          <geom name="FR_thigh" type="capsule" fromto="0 0 0 0 0 -0.2" size="0.0245"/>
          <site name="FR_thigh_zone" type="capsule" fromto="0 0 0 0 0 -0.2" size="0.03" rgba="0 0 0 0"/>
          <body name="FR_calf" pos="0 0 -0.2">
            <inertial pos="0.00472659 0 -0.131975" mass="0.226"
                      diaginertia="0.00340344 0.00339393 3.54834e-05"/>
            <joint name="FR_calf_joint" class="calf"/>
            <geom name="FR_calf" type="capsule" fromto="0 0 0 0 0 -0.18" size="0.013"/>
            <site name="FR_calf_zone" type="capsule" fromto="0 0 0 0 0 -0.18" size="0.018" rgba="0 0 0 0"/>
            <geom name="FR_foot" class="foot" pos="0 0 -0.2"/>
            <site name="FR_foot" pos="0 0 -0.2" size="0.025"/>
          </body>
        </body>
      </body>

      <body name="FL_hip" pos="0.183 0.047 0">
        <inertial pos="-0.003311 0.000635 3.1e-05" mass="0.696"
                  diaginertia="0.000807752 0.00055293 0.000468983"/>
        <joint name="FL_hip_joint" class="hip"/>
        <geom name="FL_hip" type="cylinder" size="0.046 0.02" zaxis="0 1 0" contype="0" conaffinity="0"/>
        <body name="FL_thigh" pos="0 0.08505 0">
          <inertial pos="-0.003237 0.022327 -0.027326" mass="1.013"
                    diaginertia="0.00555739 0.00513936 0.00133944"/>
          <joint name="FL_thigh_joint" class="thigh"/>
          <geom name="FL_thigh" type="capsule" fromto="0 0 0 0 0 -0.2" size="0.0245"/>
          <site name="FL_thigh_zone" type="capsule" fromto="0 0 0 0 0 -0.2" size="0.03" rgba="0 0 0 0"/>
          <body name="FL_calf" pos="0 0 -0.2">
            <inertial pos="0.00472659 0 -0.131975" mass="0.226"
                      diaginertia="0.00340344 0.00339393 3.54834e-05"/>
            <joint name="FL_calf_joint" class="calf"/>
            <geom name="FL_calf" type="capsule" fromto="0 0 0 0 0 -0.18" size="0.013"/>
            <site name="FL_calf_zone" type="capsule" fromto="0 0 0 0 0 -0.18" size="0.018" rgba="0 0 0 0"/>
            <geom name="FL_foot" class="foot" pos="0 0 -0.2"/>
            <site name="FL_foot" pos="0 0 -0.2" size="0.025"/>
          </body>
        </body>
      </body>

      <body name="RR_hip" pos="-0.183 -0.047 0">
        <inertial pos="0.003311 -0.000635 3.1e-05" mass="0.696"
                  diaginertia="0.000807752 0.00055293 0.000468983"/>
        <joint name="RR_hip_joint" class="hip"/>
        <geom name="RR_hip" type="cylinder" size="0.046 0.02" zaxis="0 1 0" contype="0" conaffinity="0"/>
        <body name="RR_thigh" pos="0 -0.08505 0">
          <inertial pos="-0.003237 -0.022327 -0.027326" mass="1.013"
                    diaginertia="0.00555739 0.00513936 0.00133944"/>
          <joint name="RR_thigh_joint" class="thigh"/>
          <geom name="RR_thigh" type="capsule" fromto="0 0 0 0 0 -0.2" size="0.0245"/>
          <site name="RR_thigh_zone" type="capsule" fromto="0 0 0 0 0 -0.2" size="0.03" rgba="0 0 0 0"/>
          <body name="RR_calf" pos="0 0 -0.2">
            <inertial pos="0.00472659 0 -0.131975" mass="0.226"
                      diaginertia="0.00340344 0.00339393 3.54834e-05"/>
            <joint name="RR_calf_joint" class="calf"/>
            <geom name="RR_calf" type="capsule" fromto="0 0 0 0 0 -0.18" size="0.013"/>
            <site name="RR_calf_zone" type="capsule" fromto="0 0 0 0 0 -0.18" size="0.018" rgba="0 0 0 0"/>
            <geom name="RR_foot" class="foot" pos="0 0 -0.2"/>
            <site name="RR_foot" pos="0 0 -0.2" size="0.025"/>
          </body>
        </body>
      </body>

      <body name="RL_hip" pos="-0.183 0.047 0">
        <inertial pos="0.003311 0.000635 3.1e-05" mass="0.696"
                  diaginertia="0.000807752 0.00055293 0.000468983"/>
        <joint name="RL_hip_joint" class="hip"/>
        <geom name="RL_hip" type="cylinder" size="0.046 0.02" zaxis="0 1 0" contype="0" conaffinity="0"/>
        <body name="RL_thigh" pos="0 0.08505 0">
          <inertial pos="-0.003237 0.022327 -0.027326" mass="1.013"
                    diaginertia="0.00555739 0.00513936 0.00133944"/>
          <joint name="RL_thigh_joint" class="thigh"/>
          <geom name="RL_thigh" type="capsule" fromto="0 0 0 0 0 -0.2" size="0.0245"/>
          <site name="RL_thigh_zone" type="capsule" fromto="0 0 0 0 0 -0.2" size="0.03" rgba="0 0 0 0"/>
          <body name="RL_calf" pos="0 0 -0.2">
            <inertial pos="0.00472659 0 -0.131975" mass="0.226"
                      diaginertia="0.00340344 0.00339393 3.54834e-05"/>
            <joint name="RL_calf_joint" class="calf"/>
            <geom name="RL_calf" type="capsule" fromto="0 0 0 0 0 -0.18" size="0.013"/>
            <site name="RL_calf_zone" type="capsule" fromto="0 0 0 0 0 -0.18" size="0.018" rgba="0 0 0 0"/>
            <geom name="RL_foot" class="foot" pos="0 0 -0.2"/>
            <site name="RL_foot" pos="0 0 -0.2" size="0.025"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position name="FR_hip" joint="FR_hip_joint" class="hip"/>
    <position name="FR_thigh" joint="FR_thigh_joint" class="thigh"/>
    <position name="FR_calf" joint="FR_calf_joint" class="calf"/>
    <position name="FL_hip" joint="FL_hip_joint" class="hip"/>
    <position name="FL_thigh" joint="FL_thigh_joint" class="thigh"/>
    <position name="FL_calf" joint="FL_calf_joint" class="calf"/>
    <position name="RR_hip" joint="RR_hip_joint" class="hip"/>
    <position name="RR_thigh" joint="RR_thigh_joint" class="thigh"/>
    <position name="RR_calf" joint="RR_calf_joint" class="calf"/>
    <position name="RL_hip" joint="RL_hip_joint" class="hip"/>
    <position name="RL_thigh" joint="RL_thigh_joint" class="thigh"/>
    <position name="RL_calf" joint="RL_calf_joint" class="calf"/>
  </actuator>

  <sensor>
    <gyro name="gyro" site="imu"/>
    <accelerometer name="accel" site="imu"/>
    <velocimeter name="body_linvel" site="imu"/>
    <framezaxis name="body_zaxis" objtype="site" objname="imu"/>
    <touch name="FR_touch" site="FR_foot"/>
    <touch name="FL_touch" site="FL_foot"/>
    <touch name="RR_touch" site="RR_foot"/>
    <touch name="RL_touch" site="RL_foot"/>
    <!-- Contacts off the feet (a knee or shin on the ground, the trunk down): the zones enclose
         the thigh and calf capsules and the trunk box, the calf's short of the foot's contact. -->
    <touch name="FR_thigh_touch" site="FR_thigh_zone"/>
    <touch name="FR_calf_touch" site="FR_calf_zone"/>
    <touch name="FL_thigh_touch" site="FL_thigh_zone"/>
    <touch name="FL_calf_touch" site="FL_calf_zone"/>
    <touch name="RR_thigh_touch" site="RR_thigh_zone"/>
    <touch name="RR_calf_touch" site="RR_calf_zone"/>
    <touch name="RL_thigh_touch" site="RL_thigh_zone"/>
    <touch name="RL_calf_touch" site="RL_calf_zone"/>
    <touch name="trunk_touch" site="trunk_zone"/>
    <framelinvel name="FR_footvel" objtype="site" objname="FR_foot"/>
    <framelinvel name="FL_footvel" objtype="site" objname="FL_foot"/>
    <framelinvel name="RR_footvel" objtype="site" objname="RR_foot"/>
    <framelinvel name="RL_footvel" objtype="site" objname="RL_foot"/>
    <actuatorfrc name="FR_hip_tau" actuator="FR_hip"/>
    <actuatorfrc name="FR_thigh_tau" actuator="FR_thigh"/>
    <actuatorfrc name="FR_calf_tau" actuator="FR_calf"/>
    <actuatorfrc name="FL_hip_tau" actuator="FL_hip"/>
    <actuatorfrc name="FL_thigh_tau" actuator="FL_thigh"/>
    <actuatorfrc name="FL_calf_tau" actuator="FL_calf"/>
    <actuatorfrc name="RR_hip_tau" actuator="RR_hip"/>
    <actuatorfrc name="RR_thigh_tau" actuator="RR_thigh"/>
    <actuatorfrc name="RR_calf_tau" actuator="RR_calf"/>
    <actuatorfrc name="RL_hip_tau" actuator="RL_hip"/>
    <actuatorfrc name="RL_thigh_tau" actuator="RL_thigh"/>
    <actuatorfrc name="RL_calf_tau" actuator="RL_calf"/>
  </sensor>
</mujoco>
