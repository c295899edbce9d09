<!-- A gradient sky. 128 pixels a cube face: a smooth gradient needs no more (a 640x480 frame differs from
     a 512-pixel sky's by at most 1 of 255), and the compile builds every face's pixels: at 512 the sky was
     nine tenths of a model's compile (36 ms, ~2000 cart-pole steps; a sweep compiles one model a point). -->
<mujoco>
  <asset>
    <texture name="skybox" type="skybox" builtin="gradient" rgb1="0.55 0.7 0.85" rgb2="0.08 0.1 0.14"
             width="128" height="128"/>
  </asset>
</mujoco>
