<!-- Zak, Systems and Control, Exercise 1.5 (Fig. 1.27, Table 1.4): the quarter-car suspension.
     The sprung mass m_s rides on the suspension spring k_s, damper b_s and actuator F_a above the unsprung
     mass m_u, which rides on the tyre spring k_t over the road height z_r. z is up; the model is about the
     static equilibrium, so gravity is off (the book's equations have none).
     The sprung body is nested in the unsprung one, so the suspension joint's coordinate is z_s - z_u and
     k_s, b_s are its stiffness and damping, and F_a acts on both masses. The road is the activation of an
     integrator actuator (act = z_r, ctrl = d = z_r_dot) whose force on z_u is
     k_t act - k_t z_u = k_t (z_r - z_u): no moving road body, no lag. The road a video shows, the tyre spring
     and the input arrows are drawn by dynmodels/plants/quarter_car.py from this state (links, trace). -->
<mujoco model="quarter_car">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>

  <option timestep="0.0005" integrator="RK4" gravity="0 0 0"/>

  <include file="common/visual.xml"/>
  <include file="common/skybox.xml"/>
  <include file="common/materials.xml"/>

  <default>
    <geom contype="0" conaffinity="0" material="neutral"/>
  </default>

  <worldbody>
    <!-- below the drawn road (a band whose top is z_r, from z_r - 0.08): the road lies on the ground -->
    <geom name="floor" type="plane" pos="0 0 -0.1" size="4 4 0.1" material="grid"/>
    <camera name="side" pos="0 -4 0.8" xyaxes="1 0 0 0 0 1"/>
    <!-- the video's: side on, a little from above, the car at the right (the leading edge: the road goes by
         to the left) and a stretch of the road it has driven under the state overlay at the left; from 3.07 m
         and 0.9 m to the car's left (the body's end face shows), so that the whole body, 1 m long, stays
         right of the overlay's box (its left end at 387 px, the box's right at 382) and inside the frame -->
    <camera name="road" pos="-0.9036 -3.067 0.9808" xyaxes="1 0 0 0 0.1 1"/>
    <camera name="close" pos="1.2 -2.2 0.6" xyaxes="0.9 0.45 0 -0.1 0.2 1"/>
    <light name="key" pos="0 -6 4" dir="0 1 -0.6"/>
    <body name="unsprung" pos="0 0 0.3">
      <joint name="z_u" type="slide" axis="0 0 1"/>
      <!-- m_u (Table 1.4); the masses only slide: their rotational inertia only needs to be valid -->
      <inertial pos="0 0 0" mass="46" diaginertia="1 1 1"/>
      <geom name="wheel" type="cylinder" size="0.3 0.1" zaxis="0 1 0" material="rubber"/>
      <!-- the rim, so that the wheel reads as a tyre on a wheel (no mass: the inertial above is m_u's) -->
      <geom name="rim" type="cylinder" size="0.17 0.104" zaxis="0 1 0" material="dark"/>
      <body name="sprung" pos="0 0 0.6">
        <!-- stiffness k_s, damping b_s, mass m_s (Table 1.4) -->
        <joint name="suspension" type="slide" axis="0 0 1" stiffness="14384" damping="1860"/>
        <inertial pos="0 0 0" mass="355" diaginertia="10 10 10"/>
        <geom name="body" type="box" size="0.5 0.4 0.15" material="self"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="F_a" joint="suspension"/>
    <!-- the tyre: gain k_t, bias -k_t z_u with k_t = 300000 N/m (Table 1.4); act = z_r -->
    <general name="road" joint="z_u" dyntype="integrator" gaintype="fixed" gainprm="300000"
             biastype="affine" biasprm="0 -300000 0"/>
  </actuator>

  <keyframe>
    <!-- the default state x0 = (z_s - z_u, z_s_dot, z_u - z_r, z_u_dot) = 0: at rest on a level road
         (act = z_r = 0) -->
    <key name="default" qpos="0 0" qvel="0 0" act="0"/>
  </keyframe>
</mujoco>
