<!-- Zak, Systems and Control, Section 1.7.3 (Figs. 1.18-1.23), eq. (1.61): a two-phase permanent-magnet
     stepper motor with R_t = 5 rotor teeth (step 18 degrees). The rotor is a hinge with inertia I and
     viscous friction B; each stator phase is an actuator of the dynmodels.stepper_phase plugin whose
     activation is the phase current and whose control is the phase voltage. The electrical and mechanical
     numbers are chosen (see dynmodels.plants.stepper). -->
<!-- This model needs the dynmodels plugin library (dynmodels/plugins, built by `pip install .`). Python:
     `import dynmodels.plugins; dynmodels.plugins.load()` before mujoco.MjModel.from_xml_path (dynmodels.load
     does it); MuJoCo's simulate viewer or C: mj_loadPluginLibrary on dynmodels/libdynmodels_plugins.so (its
     path: `python -c "import dynmodels.plugins as p; print(p.library_path())"`). -->
<mujoco model="stepper">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>

  <option timestep="0.00005" integrator="RK4" gravity="0 0 0"/>

  <include file="common/visual.xml"/>
  <include file="common/skybox.xml"/>
  <include file="common/materials.xml"/>

  <extension>
    <plugin plugin="dynmodels.stepper_phase"/>
  </extension>

  <default>
    <geom contype="0" conaffinity="0"/>
    <default class="pole">
      <!-- no material: dynmodels.plants.stepper's decorate colours the poles per frame through
           model.geom_rgba, and a material would take over whenever that is MuJoCo's default geom rgba
           0.5 0.5 0.5 1, the grey of no current (which a pole without a material shows at rest) -->
      <geom type="box"/>
    </default>
    <!-- the rotor's permanent magnet, R_t = 5 pole pairs round its rim: visual only (inertiafromgeom is
         false: the rotor's inertia is its <inertial>). South poles at the rotor angles 2 pi k / R_t, north
         poles between: a positive current in phase a alone (the pole a1 red, a2 blue) holds the rotor at
         theta = 0 with a south pole under a1 and a north pole under a2, unlike colours facing, as magnets
         attract -->
    <default class="magnet">
      <geom type="box" size="0.0022 0.0027 0.0075"/>
      <default class="north">
        <geom material="north"/>
      </default>
      <default class="south">
        <geom material="south"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="north" rgba="0.85 0.22 0.22 1"/>
    <material name="south" rgba="0.22 0.38 0.85 1"/>
  </asset>

  <worldbody>
    <geom name="floor" type="plane" pos="0 0 -0.025" size="0.2 0.2 0.01" material="grid"/>
    <!-- top: the stator (radius 0.03) fills three quarters of a 640x480 frame's height, right of and below
         its middle (the camera 18 mm left of the axis, 7 mm towards the top and 98 mm up: the poles' sides show a
         little), so that the rotor's teeth, 243 px across, pass clear of the video's boxes, the states' at
         the top left and the legend's at the bottom left -->
    <camera name="top" pos="-0.01833 0.007403 0.09783" xyaxes="1 0 0 0 1 0"/>
    <camera name="angle" pos="0 -0.09 0.08" xyaxes="1 0 0 0 0.65 0.75"/>
    <!-- nearly overhead, in a narrow cone: the shadows fall just beside the parts and stay sharp; dimmer
         than the default, which with the headlight would wash the colours out from straight above -->
    <light name="key" pos="0 -0.04 0.3" dir="0 0.13 -1" cutoff="15" diffuse="0.4 0.4 0.4" specular="0.1 0.1 0.1"/>
    <geom name="stator" type="cylinder" pos="0 0 -0.012" size="0.03 0.01" material="dark"/>
    <!-- stator poles: dynmodels.render colours each phase's pair by its current (red +, blue -) -->
    <geom name="pole_a1" class="pole" pos="0.024 0 0" size="0.005 0.006 0.008"/>
    <geom name="pole_a2" class="pole" pos="-0.024 0 0" size="0.005 0.006 0.008"/>
    <geom name="pole_b1" class="pole" pos="0 0.024 0" size="0.006 0.005 0.008"/>
    <geom name="pole_b2" class="pole" pos="0 -0.024 0" size="0.006 0.005 0.008"/>
    <body name="rotor">
      <!-- damping B, inertia I (about the hinge; the others only need to be valid); the mass is any -->
      <joint name="theta" type="hinge" axis="0 0 1" damping="1e-5"/>
      <inertial pos="0 0 0" mass="0.02" diaginertia="1e-6 1e-6 1e-6"/>
      <geom name="rotor" type="cylinder" size="0.015 0.008" material="self"/>
      <geom name="pointer" type="box" pos="0.012 0 0.009" size="0.006 0.0015 0.001" material="effector"/>
      <!-- the magnet's poles, south and north in turn every 36 degrees (pi / R_t), the south at 0 under
           the pointer: at angle a = k pi / 5, pos = 0.0165 (cos a, sin a), euler = (0, 0, a); written out
           (dm_control's MJCF parser has no replicate) -->
      <geom name="south0" class="south" pos="0.0165 0 0"/>
      <!-- 36 degrees -->
      <geom name="north0" class="north" pos="0.013349 0.009698 0" euler="0 0 0.628319"/>
      <!-- 72 degrees -->
      <geom name="south1" class="south" pos="0.005099 0.015692 0" euler="0 0 1.256637"/>
      <!-- 108 degrees -->
      <geom name="north1" class="north" pos="-0.005099 0.015692 0" euler="0 0 1.884956"/>
      <!-- 144 degrees -->
      <geom name="south2" class="south" pos="-0.013349 0.009698 0" euler="0 0 2.513274"/>
      <!-- 180 degrees -->
      <geom name="north2" class="north" pos="-0.0165 0 0" euler="0 0 3.141593"/>
      <!-- 216 degrees -->
      <geom name="south3" class="south" pos="-0.013349 -0.009698 0" euler="0 0 3.769911"/>
      <!-- 252 degrees -->
      <geom name="north3" class="north" pos="-0.005099 -0.015692 0" euler="0 0 4.398230"/>
      <!-- 288 degrees -->
      <geom name="south4" class="south" pos="0.005099 -0.015692 0" euler="0 0 5.026548"/>
      <!-- 324 degrees -->
      <geom name="north4" class="north" pos="0.013349 -0.009698 0" euler="0 0 5.654867"/>
    </body>
  </worldbody>

  <actuator>
    <!-- R, L, K_b, R_t: the plant's parameters (dynmodels.plants.stepper) -->
    <plugin name="v_a" plugin="dynmodels.stepper_phase" joint="theta" actdim="1">
      <config key="R" value="10"/>
      <config key="L" value="0.01"/>
      <config key="K_b" value="0.02"/>
      <config key="R_t" value="5"/>
      <config key="phase" value="a"/>
    </plugin>
    <plugin name="v_b" plugin="dynmodels.stepper_phase" joint="theta" actdim="1">
      <config key="R" value="10"/>
      <config key="L" value="0.01"/>
      <config key="K_b" value="0.02"/>
      <config key="R_t" value="5"/>
      <config key="phase" value="b"/>
    </plugin>
  </actuator>

  <keyframe>
    <!-- the default state x0 = (theta, omega, i_a, i_b) = 0: at rest, no current (act = i_a, i_b) -->
    <key name="default" qpos="0" qvel="0" act="0 0"/>
  </keyframe>
</mujoco>
