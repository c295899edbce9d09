<!-- Zak, Systems and Control, Section 1.7.4 (Fig. 1.24), eqs. (1.62)-(1.79): the stick balancer.
     A cart of mass M on a level track (force u, Coulomb friction mu_c sign(x_dot)) carries a uniform
     stick of mass m and length 2l hinged at its lower end; theta from the upward vertical, positive
     tipping the stick toward +x. The book gives no numbers: dynmodels.plants.cartpole says what it chose.
     Coulomb friction is MuJoCo's dof frictionloss, a soft constraint whose force is exactly mu_c while
     the cart slides; solreffriction/solimpfriction set how sharply it sticks (see the plant module). -->
<mujoco model="cartpole">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>

  <!-- warmstart off: from MuJoCo 4.1 an RK4 stage's Newton solve starts from the step's warm start and stops
       short of the friction row's exact force (the RK4 error at 5 ms grew from 4.1e-8 to 7.1e-8, and
       its order fell to 3.2); a cold start solves that single row exactly, as 4.0.1 did -->
  <option timestep="0.001" integrator="RK4" gravity="0 0 -9.8" tolerance="1e-12">
    <flag warmstart="disable"/>
  </option>

  <include file="common/visual.xml"/>
  <include file="common/skybox.xml"/>
  <include file="common/materials.xml"/>

  <default>
    <geom contype="0" conaffinity="0" material="neutral"/>
    <!-- the rail's distance marks, hung under it against the sky: one a metre, a longer one every 5 m
         (the draw spec writes the metres under those) -->
    <default class="tick">
      <geom type="box" size="0.012 0.012 0.04" material="dark"/>
      <default class="tick5">
        <geom size="0.018 0.018 0.09"/>
      </default>
    </default>
  </default>

  <worldbody>
    <!-- the floor below the 1 m stick's reach, so that a swing through the bottom stays in view; the cameras
         level with the pivot, the stick's whole circle in their frame -->
    <geom name="floor" type="plane" pos="0 0 -1.15" size="60 8 0.1" material="grid"/>
    <camera name="front" pos="0 -6 0" xyaxes="1 0 0 0 0 1"/>
    <camera name="track" mode="trackcom" pos="0 -3.2 0" xyaxes="1 0 0 0 0 1"/>
    <!-- the key light follows the cart and stick (their centre of mass), so the floor round the cart stays
         lit and its shadows stay under it however far it drives (the gallery's run: x from 0 to 31 m) -->
    <light name="key" mode="trackcom" pos="0 -6 4" dir="0 1 -0.6"/>
    <geom name="rail" type="capsule" fromto="-50 0 -0.1 50 0 -0.1" size="0.02" material="dark"/>
    <!-- a mark every metre from -2 to 40 m, each from the rail's underside (z = -0.12) down -->
    <geom name="tick-2" class="tick" pos="-2 0 -0.14"/>
    <geom name="tick-1" class="tick" pos="-1 0 -0.14"/>
    <geom name="tick0" class="tick5" pos="0 0 -0.19"/>
    <geom name="tick1" class="tick" pos="1 0 -0.14"/>
    <geom name="tick2" class="tick" pos="2 0 -0.14"/>
    <geom name="tick3" class="tick" pos="3 0 -0.14"/>
    <geom name="tick4" class="tick" pos="4 0 -0.14"/>
    <geom name="tick5" class="tick5" pos="5 0 -0.19"/>
    <geom name="tick6" class="tick" pos="6 0 -0.14"/>
    <geom name="tick7" class="tick" pos="7 0 -0.14"/>
    <geom name="tick8" class="tick" pos="8 0 -0.14"/>
    <geom name="tick9" class="tick" pos="9 0 -0.14"/>
    <geom name="tick10" class="tick5" pos="10 0 -0.19"/>
    <geom name="tick11" class="tick" pos="11 0 -0.14"/>
    <geom name="tick12" class="tick" pos="12 0 -0.14"/>
    <geom name="tick13" class="tick" pos="13 0 -0.14"/>
    <geom name="tick14" class="tick" pos="14 0 -0.14"/>
    <geom name="tick15" class="tick5" pos="15 0 -0.19"/>
    <geom name="tick16" class="tick" pos="16 0 -0.14"/>
    <geom name="tick17" class="tick" pos="17 0 -0.14"/>
    <geom name="tick18" class="tick" pos="18 0 -0.14"/>
    <geom name="tick19" class="tick" pos="19 0 -0.14"/>
    <geom name="tick20" class="tick5" pos="20 0 -0.19"/>
    <geom name="tick21" class="tick" pos="21 0 -0.14"/>
    <geom name="tick22" class="tick" pos="22 0 -0.14"/>
    <geom name="tick23" class="tick" pos="23 0 -0.14"/>
    <geom name="tick24" class="tick" pos="24 0 -0.14"/>
    <geom name="tick25" class="tick5" pos="25 0 -0.19"/>
    <geom name="tick26" class="tick" pos="26 0 -0.14"/>
    <geom name="tick27" class="tick" pos="27 0 -0.14"/>
    <geom name="tick28" class="tick" pos="28 0 -0.14"/>
    <geom name="tick29" class="tick" pos="29 0 -0.14"/>
    <geom name="tick30" class="tick5" pos="30 0 -0.19"/>
    <geom name="tick31" class="tick" pos="31 0 -0.14"/>
    <geom name="tick32" class="tick" pos="32 0 -0.14"/>
    <geom name="tick33" class="tick" pos="33 0 -0.14"/>
    <geom name="tick34" class="tick" pos="34 0 -0.14"/>
    <geom name="tick35" class="tick5" pos="35 0 -0.19"/>
    <geom name="tick36" class="tick" pos="36 0 -0.14"/>
    <geom name="tick37" class="tick" pos="37 0 -0.14"/>
    <geom name="tick38" class="tick" pos="38 0 -0.14"/>
    <geom name="tick39" class="tick" pos="39 0 -0.14"/>
    <geom name="tick40" class="tick5" pos="40 0 -0.19"/>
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
