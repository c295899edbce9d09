<!-- Zak, Systems and Control, Exercise 1.9 (Fig. 1.32): a mass M on a spring K and damper B, force F.
     x is measured from the spring's rest position. The book gives no numbers: see the plant module. -->
<mujoco model="mass_spring_damper">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>

  <option timestep="0.002" integrator="RK4" gravity="0 0 -9.81"/>

  <include file="common/visual.xml"/>
  <include file="common/skybox.xml"/>
  <include file="common/materials.xml"/>

  <default>
    <geom contype="0" conaffinity="0" material="neutral"/>
  </default>

  <worldbody>
    <geom name="ground" type="plane" pos="0 0 -0.13" size="3 3 0.1" material="grid"/>
    <!-- side (the videos'): 1.8 m out, centred between the wall and the mass's travel (-0.25 to 0.27 m in
         the gallery's run): the wall, spring, damper, mass and force arrow fill the frame -->
    <camera name="side" pos="-0.15 -1.8 0.25" xyaxes="1 0 0 0 0.1 1"/>
    <camera name="close" pos="0 -1.2 0.3" xyaxes="1 0 0 0 0.2 1"/>
    <light name="key" pos="0 -3 2" dir="0 1 -0.6"/>
    <geom name="wall" type="box" pos="-0.8 0 0.1" size="0.02 0.3 0.3" material="ground"/>
    <geom name="floor" type="box" pos="0 0 -0.11" size="1 0.3 0.01" material="ground"/>
    <body name="mass">
      <!-- stiffness K, damping B, mass M; the mass only slides: its rotational inertia only needs to be
           valid -->
      <joint name="x" type="slide" axis="1 0 0" stiffness="100" damping="2"/>
      <inertial pos="0 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
      <geom name="mass" type="box" size="0.1 0.1 0.1" material="self"/>
    </body>
  </worldbody>

  <actuator>
    <motor name="F" joint="x"/>
  </actuator>

  <keyframe>
    <!-- the default state x0 = (x, x_dot) = (0.1, 0): released 0.1 m from the spring's rest position -->
    <key name="default" qpos="0.1" qvel="0"/>
  </keyframe>
</mujoco>
