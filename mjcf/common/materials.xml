<!-- Materials shared by the dynmodels models: every colour a part of more than one model has (a colour
     only one model uses is a material in that file's own <asset>). No geom outside mjcf/common sets an
     rgba: a part takes its colour from one of these (tests/test_mjcf.py holds the rules). -->
<mujoco>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.22 0.26 0.3" rgb2="0.28 0.32 0.36"
             width="512" height="512" mark="edge" markrgb="0.4 0.45 0.5"/>
    <!-- the floor or road plane of every model: the checker tinted by the neutral colour, matt
         (at 0.1 it mirrored the springs, walls and ladders standing on it, and 0.03 still did): no mirror -->
    <material name="grid" texture="grid" texrepeat="1 1" texuniform="true" reflectance="0"
              rgba="0.7 0.7 0.75 1"/>
    <!-- every part without a role of its own: each model's default geom material -->
    <material name="neutral" rgba="0.7 0.7 0.75 1"/>
    <!-- the body the input drives: cart, motor, mass, rotor, car body of the quarter car -->
    <material name="self" rgba="0.2 0.4 0.7 1"/>
    <!-- what the eye follows: stick, bob, load masses, pointers -->
    <material name="effector" rgba="0.8 0.3 0.2 1"/>
    <!-- dm_control's reward visualisation (suite.load(..., visualize_reward=True)) blends self, effector
         and target between their _default and _highlight colours by reward^4; the _default colours are
         the materials' own, so a model looks the same with it off. target marks a task's goal. -->
    <material name="self_default" rgba="0.2 0.4 0.7 1"/>
    <material name="self_highlight" rgba="0.2 0.7 0.3 1"/>
    <material name="effector_default" rgba="0.8 0.3 0.2 1"/>
    <material name="effector_highlight" rgba="0.2 0.7 0.3 1"/>
    <material name="target" rgba="0.3 0.7 0.3 0.4"/>
    <material name="target_default" rgba="0.3 0.7 0.3 0.4"/>
    <material name="target_highlight" rgba="0.3 0.9 0.3 0.6"/>
    <!-- fixed hardware: hubs, rail, stator -->
    <material name="dark" rgba="0.3 0.3 0.3 1"/>
    <!-- fixed supports: wall and table boxes -->
    <material name="ground" rgba="0.4 0.4 0.4 1"/>
    <!-- wheels and tyres -->
    <material name="rubber" rgba="0.15 0.15 0.15 1"/>
  </asset>
</mujoco>
