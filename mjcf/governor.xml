<!-- Zak, Systems and Control, Section 1.7.1 (Figs. 1.4, 1.10), eq. (1.38): Watt's flyball governor as the
     machine it is (the truth model). A spindle turns about z at N times the engine speed; two weights of
     mass m hang on unit-length arms hinged on the spindle axis, swinging out in opposite directions, with
     hinge friction b. The engine flywheel I, geared to the spindle, is the spindle's armature I / N^2.
     The steam valve (dynmodels.governor_valve plugin) reads the arm angle and drives the spindle with
     (kappa cos(phi) - tau - dtau) / N. Numbers are chosen: see dynmodels.plants.governor. -->
<!-- This model needs the dynmodels plugin library (dynmodels/plugins, built by `pip install .`). Python:
     `import dynmodels.plugins; dynmodels.plugins.load()` before mujoco.MjModel.from_xml_path (dynmodels.load
     does it); MuJoCo's simulate viewer or C: mj_loadPluginLibrary on dynmodels/libdynmodels_plugins.so (its
     path: `python -c "import dynmodels.plugins as p; print(p.library_path())"`). -->
<mujoco model="governor">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>

  <option timestep="0.01" integrator="RK4" gravity="0 0 -9.81"/>

  <include file="common/visual.xml"/>
  <include file="common/skybox.xml"/>
  <include file="common/materials.xml"/>

  <extension>
    <plugin plugin="dynmodels.governor_valve"/>
  </extension>

  <default>
    <geom contype="0" conaffinity="0" material="neutral"/>
    <!-- every geom is drawing only: inertiafromgeom is false, so the masses are the <inertial>s (the book's
         point masses) and the flywheel is the spindle's armature, whatever the geoms' sizes -->
    <default class="arm">
      <!-- damping: the hinge friction b -->
      <joint type="hinge" damping="5"/>
      <geom type="capsule" size="0.035" material="steel"/>
    </default>
    <default class="ball">
      <geom type="sphere" size="0.13" material="brass"/>
    </default>
    <default class="flywheel">
      <geom material="iron"/>
      <default class="rib">
        <geom type="capsule" size="0.03" material="steel"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="steel" rgba="0.6 0.6 0.6 1"/>
    <material name="brass" rgba="0.8 0.6 0.2 1"/>
    <material name="iron" rgba="0.36 0.33 0.38 1"/>
  </asset>

  <worldbody>
    <geom name="floor" type="plane" pos="0 0 -1.8" size="4 4 0.1" material="grid"/>
    <camera name="front" pos="0 -5 -0.3" xyaxes="1 0 0 0 0.05 1"/>
    <!-- close (the videos'): 25 degrees right of the front and 20 above, fovy 35, from 3.74 m and moved to its
         right and up (the machine at the frame's left and low, the overlay's boxes top right over the empty
         sky: dynmodels.plants.governor's overlay_right): the arms, balls, spindle, flywheel, the valve and the
         load's arrow fill the frame's left three quarters with a margin, the swung-out arms below the boxes -->
    <camera name="close" pos="1.781 -3.007 0.6702" xyaxes="0.9063 0.4226 0 -0.1445 0.31 0.9397" fovy="35"/>
    <!-- from the front right, on the camera's side, 28 degrees up, at the spindle's middle: the arms'
         shadows fall behind the flywheel onto the floor; a cone of 25 degrees, just wider than the
         machine, spends the shadow map on it -->
    <light name="key" pos="2.5 -4.5 2.2" dir="-0.4266 0.7679 -0.4778" cutoff="25"/>
    <!-- the fixed pedestal, from the floor to the flywheel's bearing -->
    <geom name="column" type="cylinder" pos="0 0 -1.54" size="0.09 0.26" material="dark"/>
    <body name="spindle">
      <!-- armature = I / N^2 = 5000 / 0.6^2: the flywheel seen through the gear -->
      <joint name="spindle" type="hinge" axis="0 0 1" armature="13888.888888888889"/>
      <!-- the spindle itself is a book point mass, 0.4 m (1 um)^2 = 4e-13 for m = 1 kg
           (dynmodels.plant.point_inertia) -->
      <inertial pos="0 0 0" mass="1" diaginertia="4e-13 4e-13 4e-13"/>
      <geom name="spindle" type="cylinder" fromto="0 0 -1.28 0 0 0.2" size="0.04"/>
      <geom name="head" type="cylinder" size="0.07 0.05"/>
      <!-- the flywheel, drawn on the spindle: the model's flywheel is the spindle's armature I / N^2 (the
           flywheel seen through the gear), so it turns with the spindle, at N omega. A disc, its rim 0.81 m
           in radius, with a steel hub and ribs across its top face every 60 degrees (0.72 (cos 60, sin 60)
           = (0.36, 0.6235)) that show it turning -->
      <geom name="rim" class="flywheel" type="cylinder" pos="0 0 -1.2" size="0.81 0.06"/>
      <geom name="hub" class="rib" type="cylinder" pos="0 0 -1.2" size="0.12 0.1"/>
      <geom name="rib1" class="rib" fromto="-0.72 0 -1.14 0.72 0 -1.14"/>
      <geom name="rib2" class="rib" fromto="-0.36 -0.6235 -1.14 0.36 0.6235 -1.14"/>
      <geom name="rib3" class="rib" fromto="-0.36 0.6235 -1.14 0.36 -0.6235 -1.14"/>
      <!-- axis +y swings this weight toward -x, axis -y the other toward +x: both phi > 0 outward -->
      <body name="arm1">
        <joint name="arm1" class="arm" axis="0 1 0"/>
        <!-- each weight is a book point mass m = 2.5 kg at the arm's end: 0.4 m (1 um)^2 = 1e-12 -->
        <inertial pos="0 0 -1" mass="2.5" diaginertia="1e-12 1e-12 1e-12"/>
        <geom name="rod1" class="arm" fromto="0 0 0 0 0 -1"/>
        <geom name="ball1" class="ball" pos="0 0 -1"/>
      </body>
      <body name="arm2">
        <joint name="arm2" class="arm" axis="0 -1 0"/>
        <inertial pos="0 0 -1" mass="2.5" diaginertia="1e-12 1e-12 1e-12"/>
        <geom name="rod2" class="arm" fromto="0 0 0 0 0 -1"/>
        <geom name="ball2" class="ball" pos="0 0 -1"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <!-- kappa, tau, N: the plant's parameters (dynmodels.plants.governor); arm1, arm2: the arm joints -->
    <plugin name="dtau" plugin="dynmodels.governor_valve" joint="spindle">
      <config key="kappa" value="11314"/>
      <config key="tau" value="8000"/>
      <config key="N" value="0.6"/>
      <config key="arm1" value="arm1"/>
      <config key="arm2" value="arm2"/>
    </plugin>
  </actuator>

  <keyframe>
    <!-- the default state x0 = (phi, phi_dot, omega) = (pi/4 + 0.1, 0, 6.2): both arms at
         phi = 0.8853981633974483, the spindle turning at N omega = 0.6 * 6.2 = 3.72 rad/s -->
    <key name="default" qpos="0 0.8853981633974483 0.8853981633974483" qvel="3.72 0 0"/>
  </keyframe>
</mujoco>
