<!-- Zak, Systems and Control, Example 1.3 (Figs. 1.8, 1.9), eq. (1.33): the theta-r robot arm.
     An arm turns in a vertical plane about a hub (torque T_theta); a lumped mass m1 sits at the fixed
     radius r1 and the load m2 rides a piston at the variable radius r (force F_r). The book's plane is
     MuJoCo's x-z plane: theta from the +x axis toward +z (up), gravity along -z.
     Book values: m1 = 10 kg, r1 = 1 m, m2 = 3 kg, g = 10 m/s^2. -->
<mujoco model="theta_r">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>

  <option timestep="0.005" integrator="RK4" gravity="0 0 -10"/>

  <include file="common/visual.xml"/>
  <include file="common/skybox.xml"/>
  <include file="common/materials.xml"/>

  <default>
    <geom contype="0" conaffinity="0" material="neutral"/>
    <default class="mass">
      <geom type="sphere" material="effector"/>
    </default>
  </default>

  <worldbody>
    <geom name="floor" type="plane" pos="0 0 -2.6" size="6 6 0.1" material="grid"/>
    <!-- front (the videos'): 3.62 m out (160 px a metre at the hub), level, 0.575 m left of the hub and 0.41 m
         above it: over the gallery's run the arm sweeps theta from -0.64 to 1.72 with the load out to r = 1.49,
         up and to the right of the hub, which sits right of the frame's middle, so that the arm, its masses and
         arrows stay right of the overlay's boxes at the left -->
    <camera name="front" pos="-0.575 -3.62 0.406" xyaxes="1 0 0 0 0 1"/>
    <camera name="close" pos="0 -3.5 0.8" xyaxes="1 0 0 0 0.3 1"/>
    <light name="key" pos="0 -6 4" dir="0 1 -0.6"/>
    <geom name="hub" type="cylinder" size="0.1 0.06" zaxis="0 1 0" material="dark"/>
    <body name="arm">
      <!-- axis -y: a positive theta turns +x toward +z -->
      <joint name="theta" type="hinge" axis="0 -1 0"/>
      <!-- the lumped mass m1 = 10 kg at r1 = 1 m is a book point mass: 0.4 m1 (1 um)^2 = 4e-12
           (dynmodels.plant.point_inertia) -->
      <inertial pos="1 0 0" mass="10" diaginertia="4e-12 4e-12 4e-12"/>
      <!-- the book's outer cylinder (Fig. 1.8), blue, not the neutral grey: the arm must stand out against
           the pale sky. Its lumped mass m1 is the blue ball at its mouth (r1); the load's piston slides in it -->
      <geom name="cylinder" type="capsule" fromto="0 0 0 1 0 0" size="0.06" material="self"/>
      <geom name="m1" type="sphere" pos="1 0 0" size="0.13" material="self"/>
      <body name="load">
        <joint name="r" type="slide" axis="1 0 0"/>
        <!-- the load m2 = 3 kg, a book point mass: 0.4 m2 (1 um)^2 = 1.2e-12 -->
        <inertial pos="0 0 0" mass="3" diaginertia="1.2e-12 1.2e-12 1.2e-12"/>
        <!-- the telescoping piston, 0.6 m behind the load: over the gallery's run (0.51 <= r <= 1.49) its
             inner end stays inside the cylinder (below r1 = 1) and in front of the hub (above -0.1) -->
        <geom name="piston" type="capsule" fromto="-0.6 0 0 0 0 0" size="0.035" material="dark"/>
        <geom name="m2" class="mass" size="0.1"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="T_theta" joint="theta"/>
    <motor name="F_r" joint="r"/>
  </actuator>

  <keyframe>
    <!-- the default state x0 = (theta, theta_dot, r, r_dot) = (0.5, 0, 1, 0): at rest -->
    <key name="default" qpos="0.5 1" qvel="0 0"/>
  </keyframe>
</mujoco>
