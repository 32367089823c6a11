<mujoco model="snake_scene">
  <!--
    The snake on a flat floor. Contact: elliptic cones, solref time constant 2 timesteps
    (0.002 s, the stiffest MuJoCo allows at timestep 0.001 s) on both the wheels and the floor,
    so that the wheel-floor contact gets it (MuJoCo mixes the two geoms' solref), and the floor
    friction equal to the wheels' (MuJoCo takes the larger of the two). See models/README.md.
  -->
  <include file="snake.xml"/>

  <option timestep="0.001" integrator="Euler" cone="elliptic"/>

  <statistic center="0 0 0.3" extent="2.5"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <rgba haze="0.15 0.25 0.35 1"/>
    <global azimuth="120" elevation="-25"/>
  </visual>

  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" width="512"
             height="3072"/>
    <texture type="2d" name="groundplane" builtin="checker" mark="edge" rgb1="0.2 0.3 0.4"
             rgb2="0.1 0.2 0.3" markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="groundplane" texture="groundplane" texuniform="true" texrepeat="5 5"
              reflectance="0.2"/>
  </asset>

  <worldbody>
    <light pos="0 0 4" dir="0 0 -1" directional="true"/>
    <geom name="floor" size="0 0 0.05" type="plane" material="groundplane" contype="0"
          conaffinity="1" condim="3" friction="1 0.005 0.0001" solref="0.002 1"/>
    <camera name="track" mode="targetbody" target="mid" pos="0 -5 4"/>
  </worldbody>

  <sensor>
    <!-- data="found force": 4 numbers per wheel, found flag then the force. -->
    <contact name="contact_wheel_tail_left" geom1="wheel_tail_left_collision" geom2="floor"
             data="found force" reduce="netforce" num="1"/>
    <contact name="contact_wheel_tail_right" geom1="wheel_tail_right_collision" geom2="floor"
             data="found force" reduce="netforce" num="1"/>
    <contact name="contact_wheel_mid_left" geom1="wheel_mid_left_collision" geom2="floor"
             data="found force" reduce="netforce" num="1"/>
    <contact name="contact_wheel_mid_right" geom1="wheel_mid_right_collision" geom2="floor"
             data="found force" reduce="netforce" num="1"/>
    <contact name="contact_wheel_head_left" geom1="wheel_head_left_collision" geom2="floor"
             data="found force" reduce="netforce" num="1"/>
    <contact name="contact_wheel_head_right" geom1="wheel_head_right_collision" geom2="floor"
             data="found force" reduce="netforce" num="1"/>
  </sensor>
</mujoco>
