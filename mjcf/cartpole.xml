<!-- Zak, Systems and Control, Section 1.7.4 (Fig. 1.24), eqs. (1.62)-(1.79): the stick balancer.
     A cart of mass M on a level track (force u, Coulomb friction mu_c sign(x_dot)) carries a uniform
     stick of mass m and length 2l hinged at its lower end; theta from the upward vertical, positive
     tipping the stick toward +x. The book gives no numbers: dynmodels.plants.cartpole says what it chose.
     Coulomb friction is MuJoCo's dof frictionloss, a soft constraint whose force is exactly mu_c while
     the cart slides; solreffriction/solimpfriction set how sharply it sticks (see the plant module). -->
<mujoco model="cartpole">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>

  <option timestep="0.001" integrator="RK4" gravity="0 0 -9.8" tolerance="1e-12"/>

  <include file="common/visual.xml"/>
  <include file="common/skybox.xml"/>
  <include file="common/materials.xml"/>

  <default>
    <geom contype="0" conaffinity="0" material="neutral"/>
  </default>

  <worldbody>
    <!-- the floor below the 1 m stick's reach, so that a swing through the bottom stays in view; the cameras
         level with the pivot, the stick's whole circle in their frame -->
    <geom name="floor" type="plane" pos="0 0 -1.15" size="60 8 0.1" material="grid"/>
    <camera name="front" pos="0 -6 0" xyaxes="1 0 0 0 0 1"/>
    <camera name="track" mode="trackcom" pos="0 -3.2 0" xyaxes="1 0 0 0 0 1"/>
    <light name="key" pos="0 -6 4" dir="0 1 -0.6"/>
    <geom name="rail" type="capsule" fromto="-50 0 -0.1 50 0 -0.1" size="0.02" material="dark"/>
    <body name="cart">
      <joint name="slider" type="slide" axis="1 0 0" frictionloss="1"
             solreffriction="0.002 1" solimpfriction="0.99 0.99 0.001"/>
      <!-- the cart only slides: its rotational inertia only needs to be valid -->
      <inertial pos="0 0 0" mass="1" diaginertia="0.01 0.02 0.02"/>
      <geom name="cart" type="box" size="0.2 0.1 0.08" material="self"/>
      <body name="stick">
        <joint name="hinge" type="hinge" axis="0 1 0"/>
        <!-- uniform stick of length 2l: centre of gravity at l, I = m l^2 / 3 about it (0.1 * 0.5^2 / 3);
             about its axis a book point mass, 0.4 m (1 um)^2 = 4e-14 (dynmodels.plant.point_inertia) -->
        <inertial pos="0 0 0.5" mass="0.1" diaginertia="0.008333333333333333 0.008333333333333333 4e-14"/>
        <geom name="stick" type="capsule" fromto="0 0 0 0 0 1" size="0.02" material="effector"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="u" joint="slider"/>
  </actuator>

  <keyframe>
    <!-- the default state x0 = (theta, theta_dot, x, x_dot) = (0.1, 0, 0, 0): qpos = (x, theta) -->
    <key name="default" qpos="0 0.1" qvel="0 0"/>
  </keyframe>
</mujoco>
