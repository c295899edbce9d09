<!-- Zak, Systems and Control, Exercise 1.6 (Figs. 1.28, 1.29, Table 1.5): a machine-tool table drive.
     A motor (inertia I_m, viscous c_m, torque tau_m) drives the lead screw through a gear N = N1/N2; the
     screw is a torsional spring k between N theta_m and the load angle theta_l; the load has I_l, c_l.
     Gear and screw together are one fixed tendon of length N theta_m - theta_l with stiffness k, so
     MuJoCo applies -N k (N theta_m - theta_l) to the motor and +k (N theta_m - theta_l) to the load.
     Table 1.5: I_m = 1e-4, I_l = 1e-3 N m s^2/rad, c_m = c_l = 0.01 N m s/rad, k = 1 N m/rad, N = 1/5.
     The mount, gearbox, bearing, load wheel and stripes are drawing only (no contact, no mass); a video
     draws the screw's twist over it (dynmodels.plants.machine_tool). -->
<mujoco model="machine_tool">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>

  <option timestep="0.0005" integrator="RK4" gravity="0 0 0"/>

  <include file="common/visual.xml"/>
  <include file="common/skybox.xml"/>
  <include file="common/materials.xml"/>

  <default>
    <geom contype="0" conaffinity="0" material="neutral"/>
    <default class="shaft">
      <!-- rotors turn about x; their inertia about x is set from I_m, I_l by the plant module -->
      <joint type="hinge" axis="1 0 0"/>
    </default>
    <default class="stand">
      <!-- fixed supports, drawn only (the world's geoms carry nothing) -->
      <geom type="box" material="ground"/>
    </default>
    <default class="pointer">
      <!-- a stripe on a rotor: a plain cylinder turning about its own axis looks still -->
      <geom type="box" material="neutral"/>
    </default>
    <default class="point">
      <!-- where the video's drawing attaches (dynmodels.plants.machine_tool.links); hidden -->
      <site group="5"/>
    </default>
  </default>

  <worldbody>
    <geom name="floor" type="plane" pos="0 0 -0.15" size="2 2 0.1" material="grid"/>
    <camera name="side" pos="0 -1.2 0.3" xyaxes="1 0 0 0 0.25 1"/>
    <camera name="close" pos="0.3 -0.5 0.2" xyaxes="1 0 0 0 0.3 1"/>
    <!-- the video's: from behind the motor's end, so that the screw's twist shows as its marks turn
         (seen from this side a mark turned 0 to 1.5 rad, the check run's, never points along the view);
         0.12 m further back along its view than at first (0.58 0.55 0.46), so that the motor's mount and its
         torque arrow stay in the frame, then moved 0.17 m to its left and 0.02 m down: the drive right of the
         frame's middle and low, the screw's marks clear of the overlay's box at the top left -->
    <camera name="drive" pos="0.7653 0.4648 0.5343" xyaxes="-0.602 0.799 0 -0.371 -0.28 0.885"/>
    <light name="key" pos="1.2 1.5 2" dir="-0.45 -0.55 -0.7"/>
    <!-- the motor's mount, the gearbox (gear N = N1/N2 inside) and the lead screw's bearing block -->
    <geom name="mount" class="stand" pos="0.3 0 -0.1" size="0.05 0.04 0.05"/>
    <geom name="gearbox" class="stand" pos="0.19 0 -0.045" size="0.05 0.06 0.105" material="dark"/>
    <geom name="bearing" class="stand" pos="-0.475 0 -0.06" size="0.02 0.035 0.09"/>
    <!-- the screw's ends: it leaves the gearbox at screw_in and meets the load at screw_out -->
    <site name="screw_in" class="point" pos="0.14 0 0"/>
    <site name="screw_out" class="point" pos="-0.44 0 0"/>
    <body name="motor" pos="0.3 0 0">
      <!-- damping c_m, inertia I_m (Table 1.5); the mass only needs to be valid: a rotor only turns -->
      <joint name="theta_m" class="shaft" damping="0.01"/>
      <inertial pos="0 0 0" mass="0.5" diaginertia="1e-4 1e-4 1e-4"/>
      <geom name="motor" type="cylinder" size="0.05 0.06" zaxis="1 0 0" material="self"/>
      <!-- its angle theta_m: a stripe along the top and a hand on the end face, both at +z at rest -->
      <geom name="motor_stripe" class="pointer" pos="0 0 0.05" size="0.061 0.008 0.004"/>
      <geom name="motor_hand" class="pointer" pos="0.061 0 0.027" size="0.004 0.008 0.027"/>
    </body>
    <body name="load" pos="-0.3 0 0">
      <!-- damping c_l, inertia I_l (Table 1.5); the mass only needs to be valid. The screw is drawn rigid
           here; the video draws its twist over it -->
      <joint name="theta_l" class="shaft" damping="0.01"/>
      <inertial pos="0 0 0" mass="2" diaginertia="1e-3 1e-3 1e-3"/>
      <geom name="screw" type="cylinder" fromto="0.44 0 0 -0.245 0 0" size="0.012"/>
      <!-- the load (table and workpiece seen through the screw) as a wheel at the screw's end; its angle
           theta_l, the book's output, as the motor's: a stripe on the rim and a hand, at +z at rest -->
      <geom name="load" type="cylinder" pos="-0.225 0 0" size="0.08 0.02" zaxis="1 0 0" material="effector"/>
      <geom name="marker" class="pointer" pos="-0.225 0 0.08" size="0.021 0.008 0.004"/>
      <geom name="load_hand" class="pointer" pos="-0.204 0 0.042" size="0.004 0.008 0.038"/>
    </body>
  </worldbody>

  <tendon>
    <!-- length N theta_m - theta_l: coef N = 1/5 on the motor, -1 on the load; stiffness k -->
    <fixed name="screw" stiffness="1" springlength="0">
      <joint joint="theta_m" coef="0.2"/>
      <joint joint="theta_l" coef="-1"/>
    </fixed>
  </tendon>

  <actuator>
    <motor name="tau_m" joint="theta_m"/>
  </actuator>

  <keyframe>
    <!-- the default state x0 = (theta_m, theta_m_dot, theta_l, theta_l_dot) = 0: at rest, screw untwisted -->
    <key name="default" qpos="0 0" qvel="0 0"/>
  </keyframe>
</mujoco>
