<!-- Zak, Systems and Control, Section 1.7.2 (Figs. 1.11-1.17), eq. (1.54), Table 1.1: a car in a
     turning manoeuvre, as a planar rigid body (slide X, slide Y, yaw hinge; MuJoCo's frame: X forward,
     Y left, Z up) with the bicycle model's lumped tyres. The dynmodels.vehicle_tyres plugin computes the
     tyre forces from the exact slip angles at every integrator stage and a drive force that holds the
     forward speed; its two actuators are the steering angles (SAE sign: positive steers right).
     Table 1.1: C_af = C_ar = 30000 N/rad, l1 = 1.20 m, l2 = 1.22 m, m = 1280 kg, I_z = 2500 kg m^2.
     The physics is the body's <inertial>, its joints and the plugin; every geom is drawing, without mass or
     contacts: the car on its wheels, the road's lanes (dynmodels.plants.vehicle steers the drawn wheels in
     videos, draws the path and the steering inputs). -->
<!-- This model needs the dynmodels plugin library (dynmodels/plugins, built by `pip install .`). Python:
     `import dynmodels.plugins; dynmodels.plugins.load()` before mujoco.MjModel.from_xml_path (dynmodels.load
     does it); MuJoCo's simulate viewer or C: mj_loadPluginLibrary on dynmodels/libdynmodels_plugins.so (its
     path: `python -c "import dynmodels.plugins as p; print(p.library_path())"`). -->
<mujoco model="vehicle">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>

  <option timestep="0.002" integrator="RK4" gravity="0 0 -9.81"/>

  <include file="common/visual.xml"/>
  <include file="common/skybox.xml"/>
  <include file="common/materials.xml"/>

  <extension>
    <!-- l1, l2, C_af, C_ar (Table 1.1), F_peak (0: linear tyres), C_shape (the magic formula's usual
         lateral shape factor): the plant's parameters (dynmodels.plants.vehicle); X, Y, yaw: the joints -->
    <plugin plugin="dynmodels.vehicle_tyres">
      <instance name="tyres">
        <config key="l1" value="1.2"/>
        <config key="l2" value="1.22"/>
        <config key="C_af" value="30000"/>
        <config key="C_ar" value="30000"/>
        <config key="F_peak" value="0"/>
        <config key="C_shape" value="1.3"/>
        <config key="X" value="X"/>
        <config key="Y" value="Y"/>
        <config key="yaw" value="yaw"/>
      </instance>
    </plugin>
  </extension>

  <default>
    <geom contype="0" conaffinity="0" material="neutral"/>
    <!-- drawing only, as every geom here: the car's mass and inertia are its <inertial> -->
    <default class="wheel">
      <!-- a 0.6 m tyre, 0.2 m wide, its axle along the body's Y -->
      <geom type="cylinder" size="0.3 0.1" zaxis="0 1 0" material="rubber"/>
    </default>
    <default class="marking">
      <!-- 15 cm of white paint, 1 cm proud of the road: no z-fighting with it -->
      <geom type="box" material="marking"/>
      <default class="dash">
        <geom size="3 0.075 0.005"/>
      </default>
      <default class="edge">
        <geom size="110 0.075 0.005"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="bodywork" rgba="0.8 0.2 0.2 1"/>
    <material name="glass" rgba="0.25 0.3 0.38 1" specular="0.6" shininess="0.8"/>
    <!-- flat colours, no texture: nothing to alias into moire towards the horizon -->
    <material name="asphalt" rgba="0.32 0.33 0.35 1"/>
    <material name="verge" rgba="0.38 0.45 0.33 1"/>
    <material name="marking" rgba="0.93 0.93 0.88 1"/>
  </asset>

  <worldbody>
    <!-- daylight without a shadow: a directional light's shadow map spans the whole model, 2 x 245 m here,
         too coarse for a car (its shadow is the sun's, in the car's body below) -->
    <light name="key" pos="0 0 30" dir="0.3 0.4 -1" directional="true" castshadow="false"
           diffuse="0.45 0.45 0.45"/>
    <!-- grass either side of the road, to the horizon -->
    <geom name="verge" type="plane" size="0 0 1" pos="0 0 -0.01" material="verge"/>
    <!-- seven 3.5 m lanes (dynmodels.suite.vehicle.LANE) from X = -20 m to 200 m (11 s at v_x = 18.3 m/s):
         the car starts in the lane centred on Y = 0; the suite's lane change targets Y = +-3.5 m; the check
         run (x0 sliding and yawing, then a double lane change) drifts right, to Y = -18 m by t = 10 s. The
         road is no longer: the model's extent, which sets the near clipping plane (1 % of it), is its length -->
    <geom name="road" type="plane" size="110 13.25 1" pos="90 -7 0" material="asphalt"/>
    <geom name="edge_left" class="edge" pos="90 5.25 0.005"/>
    <geom name="edge_right" class="edge" pos="90 -19.25 0.005"/>
    <!-- the six dashed lines between the lanes, dash_j_k at Y = 1.75 - 3.5 j m (j = 0 ... 5): 6 m of paint
         every 18 m (a motorway's 6 + 12 m), from X = -12 m to 192 m -->
    <geom name="dash_0_0" class="dash" pos="-9 1.75 0.005"/>
    <geom name="dash_0_1" class="dash" pos="9 1.75 0.005"/>
    <geom name="dash_0_2" class="dash" pos="27 1.75 0.005"/>
    <geom name="dash_0_3" class="dash" pos="45 1.75 0.005"/>
    <geom name="dash_0_4" class="dash" pos="63 1.75 0.005"/>
    <geom name="dash_0_5" class="dash" pos="81 1.75 0.005"/>
    <geom name="dash_0_6" class="dash" pos="99 1.75 0.005"/>
    <geom name="dash_0_7" class="dash" pos="117 1.75 0.005"/>
    <geom name="dash_0_8" class="dash" pos="135 1.75 0.005"/>
    <geom name="dash_0_9" class="dash" pos="153 1.75 0.005"/>
    <geom name="dash_0_10" class="dash" pos="171 1.75 0.005"/>
    <geom name="dash_0_11" class="dash" pos="189 1.75 0.005"/>
    <geom name="dash_1_0" class="dash" pos="-9 -1.75 0.005"/>
    <geom name="dash_1_1" class="dash" pos="9 -1.75 0.005"/>
    <geom name="dash_1_2" class="dash" pos="27 -1.75 0.005"/>
    <geom name="dash_1_3" class="dash" pos="45 -1.75 0.005"/>
    <geom name="dash_1_4" class="dash" pos="63 -1.75 0.005"/>
    <geom name="dash_1_5" class="dash" pos="81 -1.75 0.005"/>
    <geom name="dash_1_6" class="dash" pos="99 -1.75 0.005"/>
    <geom name="dash_1_7" class="dash" pos="117 -1.75 0.005"/>
    <geom name="dash_1_8" class="dash" pos="135 -1.75 0.005"/>
    <geom name="dash_1_9" class="dash" pos="153 -1.75 0.005"/>
    <geom name="dash_1_10" class="dash" pos="171 -1.75 0.005"/>
    <geom name="dash_1_11" class="dash" pos="189 -1.75 0.005"/>
    <geom name="dash_2_0" class="dash" pos="-9 -5.25 0.005"/>
    <geom name="dash_2_1" class="dash" pos="9 -5.25 0.005"/>
    <geom name="dash_2_2" class="dash" pos="27 -5.25 0.005"/>
    <geom name="dash_2_3" class="dash" pos="45 -5.25 0.005"/>
    <geom name="dash_2_4" class="dash" pos="63 -5.25 0.005"/>
    <geom name="dash_2_5" class="dash" pos="81 -5.25 0.005"/>
    <geom name="dash_2_6" class="dash" pos="99 -5.25 0.005"/>
    <geom name="dash_2_7" class="dash" pos="117 -5.25 0.005"/>
    <geom name="dash_2_8" class="dash" pos="135 -5.25 0.005"/>
    <geom name="dash_2_9" class="dash" pos="153 -5.25 0.005"/>
    <geom name="dash_2_10" class="dash" pos="171 -5.25 0.005"/>
    <geom name="dash_2_11" class="dash" pos="189 -5.25 0.005"/>
    <geom name="dash_3_0" class="dash" pos="-9 -8.75 0.005"/>
    <geom name="dash_3_1" class="dash" pos="9 -8.75 0.005"/>
    <geom name="dash_3_2" class="dash" pos="27 -8.75 0.005"/>
    <geom name="dash_3_3" class="dash" pos="45 -8.75 0.005"/>
    <geom name="dash_3_4" class="dash" pos="63 -8.75 0.005"/>
    <geom name="dash_3_5" class="dash" pos="81 -8.75 0.005"/>
    <geom name="dash_3_6" class="dash" pos="99 -8.75 0.005"/>
    <geom name="dash_3_7" class="dash" pos="117 -8.75 0.005"/>
    <geom name="dash_3_8" class="dash" pos="135 -8.75 0.005"/>
    <geom name="dash_3_9" class="dash" pos="153 -8.75 0.005"/>
    <geom name="dash_3_10" class="dash" pos="171 -8.75 0.005"/>
    <geom name="dash_3_11" class="dash" pos="189 -8.75 0.005"/>
    <geom name="dash_4_0" class="dash" pos="-9 -12.25 0.005"/>
    <geom name="dash_4_1" class="dash" pos="9 -12.25 0.005"/>
    <geom name="dash_4_2" class="dash" pos="27 -12.25 0.005"/>
    <geom name="dash_4_3" class="dash" pos="45 -12.25 0.005"/>
    <geom name="dash_4_4" class="dash" pos="63 -12.25 0.005"/>
    <geom name="dash_4_5" class="dash" pos="81 -12.25 0.005"/>
    <geom name="dash_4_6" class="dash" pos="99 -12.25 0.005"/>
    <geom name="dash_4_7" class="dash" pos="117 -12.25 0.005"/>
    <geom name="dash_4_8" class="dash" pos="135 -12.25 0.005"/>
    <geom name="dash_4_9" class="dash" pos="153 -12.25 0.005"/>
    <geom name="dash_4_10" class="dash" pos="171 -12.25 0.005"/>
    <geom name="dash_4_11" class="dash" pos="189 -12.25 0.005"/>
    <geom name="dash_5_0" class="dash" pos="-9 -15.75 0.005"/>
    <geom name="dash_5_1" class="dash" pos="9 -15.75 0.005"/>
    <geom name="dash_5_2" class="dash" pos="27 -15.75 0.005"/>
    <geom name="dash_5_3" class="dash" pos="45 -15.75 0.005"/>
    <geom name="dash_5_4" class="dash" pos="63 -15.75 0.005"/>
    <geom name="dash_5_5" class="dash" pos="81 -15.75 0.005"/>
    <geom name="dash_5_6" class="dash" pos="99 -15.75 0.005"/>
    <geom name="dash_5_7" class="dash" pos="117 -15.75 0.005"/>
    <geom name="dash_5_8" class="dash" pos="135 -15.75 0.005"/>
    <geom name="dash_5_9" class="dash" pos="153 -15.75 0.005"/>
    <geom name="dash_5_10" class="dash" pos="171 -15.75 0.005"/>
    <geom name="dash_5_11" class="dash" pos="189 -15.75 0.005"/>
    <body name="car" pos="0 0 0.3">
      <joint name="X" type="slide" axis="1 0 0"/>
      <joint name="Y" type="slide" axis="0 1 0"/>
      <joint name="yaw" type="hinge" axis="0 0 1"/>
      <!-- only I_z matters in the plane; the other two only need to be valid -->
      <inertial pos="0 0 0" mass="1280" diaginertia="2500 2500 2500"/>
      <!-- a sun that follows the car: its shadow map spans only its cone (a sharp shadow), and the cone
           fades out (exponent) before the map's edge -->
      <light name="sun" mode="track" pos="10 12.5 25" dir="-0.4 -0.5 -1" cutoff="60" exponent="14"
             diffuse="0.4 0.4 0.4"/>
      <!-- videos (dynmodels.plants.vehicle.video_camera): behind, right and above, looking down at the car
           and the lanes and the path around it, never at the horizon; 9.7 m from the car, which it keeps right
           of the frame's middle, so that the car and its steering arrows stay clear of the overlay's box at
           the top left -->
      <camera name="chase" mode="track" pos="-7.17 -0.5834 6.681" xyaxes="0.301 -0.954 0 0.606 0.191 0.772"/>
      <!-- the plan of the lane change: the car right of centre, its path behind it -->
      <camera name="above" mode="track" pos="-6 0 25" xyaxes="1 0 0 0 1 0"/>
      <!-- a schematic car, narrower than its track so that the wheels show from above -->
      <geom name="body" type="box" size="2.1 0.7 0.22" pos="0 0 0.2" material="bodywork"/>
      <geom name="cabin" type="box" size="0.85 0.6 0.2" pos="-0.15 0 0.62" material="glass"/>
      <!-- the axles at l1 ahead of and l2 behind the centre of gravity (Table 1.1) -->
      <site name="front_axle" pos="1.2 0 0"/>
      <site name="rear_axle" pos="-1.22 0 0"/>
      <!-- on the road (the car's origin is 0.3 m up); a 1.7 m track -->
      <geom name="front_left" class="wheel" pos="1.2 0.85 0"/>
      <geom name="front_right" class="wheel" pos="1.2 -0.85 0"/>
      <geom name="rear_left" class="wheel" pos="-1.22 0.85 0"/>
      <geom name="rear_right" class="wheel" pos="-1.22 -0.85 0"/>
    </body>
  </worldbody>

  <actuator>
    <plugin name="delta_f" instance="tyres" joint="yaw"/>
    <plugin name="delta_r" instance="tyres" joint="yaw"/>
  </actuator>

  <keyframe>
    <!-- the default state x0 = (y_dot, theta, omega_z, Y) = 0: driving straight along +X at the forward
         speed v_x = 18.3 m/s -->
    <key name="default" qpos="0 0 0" qvel="18.3 0 0"/>
  </keyframe>
</mujoco>
