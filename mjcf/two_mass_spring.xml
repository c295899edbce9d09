<!-- Zak, Systems and Control, Exercise 1.8 (Fig. 1.31): two carts on a frictionless surface joined by a
     spring k, the force u on the first cart. Positions are measured from the unstretched spring; the
     spring is a fixed tendon of length x1 - x2 with stiffness k. m1 = m2 = 1 kg (book). -->
<mujoco model="two_mass_spring">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>

  <option timestep="0.01" integrator="RK4" gravity="0 0 -9.81"/>

  <include file="common/visual.xml"/>
  <include file="common/skybox.xml"/>
  <include file="common/materials.xml"/>

  <default>
    <geom contype="0" conaffinity="0" material="neutral"/>
    <default class="cart">
      <joint type="slide" axis="1 0 0"/>
      <geom type="box" size="0.15 0.1 0.1" material="self"/>
    </default>
  </default>

  <worldbody>
    <geom name="ground" type="plane" pos="0 0 -0.13" size="6 3 0.1" material="grid"/>
    <camera name="side" pos="0 -4 0.5" xyaxes="1 0 0 0 0.1 1"/>
    <camera name="close" pos="0 -2 0.4" xyaxes="1 0 0 0 0.2 1"/>
    <!-- the carts drift together (the system's rigid-body mode): this camera (the videos') follows their
         centre of mass, 3.5 m out: 3.9 m of track in view, both carts and the force's arrow when the
         spring is stretched most (the carts' centres 2.24 m apart in the gallery's run) -->
    <camera name="track" mode="trackcom" pos="0 -3.5 0.6" xyaxes="1 0 0 0 0.15 1"/>
    <light name="key" pos="0 -4 3" dir="0 1 -0.6"/>
    <!-- the track the carts slide on, from x = -1 to 5.2: the gallery's run takes cart 1's centre from
         -0.07 to 2.31 and cart 2's from 0.5 to 4.55 (each cart 0.3 m long) -->
    <geom name="floor" type="box" pos="2.1 0 -0.11" size="3.1 0.3 0.01" material="ground"/>
    <body name="cart1" pos="-0.5 0 0" childclass="cart">
      <joint name="x1"/>
      <!-- m1 = 1 kg; a cart only slides: its rotational inertia only needs to be valid -->
      <inertial pos="0 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
      <geom name="cart1"/>
      <site name="hook1" pos="0.15 0 0"/>
    </body>
    <body name="cart2" pos="0.5 0 0" childclass="cart">
      <joint name="x2"/>
      <!-- m2 = 1 kg -->
      <inertial pos="0 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
      <geom name="cart2" material="effector"/>
      <site name="hook2" pos="-0.15 0 0"/>
    </body>
  </worldbody>

  <tendon>
    <!-- length x1 - x2, stiffness k -->
    <fixed name="spring" stiffness="1" springlength="0">
      <joint joint="x1" coef="1"/>
      <joint joint="x2" coef="-1"/>
    </fixed>
  </tendon>

  <actuator>
    <motor name="u" joint="x1"/>
  </actuator>

  <keyframe>
    <!-- the default state x0 = (x1, x1_dot, x2, x2_dot) = 0: at rest, spring unstretched -->
    <key name="default" qpos="0 0" qvel="0 0"/>
  </keyframe>
</mujoco>
