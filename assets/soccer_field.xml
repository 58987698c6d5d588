<!-- RoboCup 3D (SimSpark) field for feaso_jax: design.md §2-§3.
     Units: metres, kilograms, seconds. x toward the right goal, y to the left of the
     home team (which defends x = -15), z up, origin at the centre spot.
     The ball is the only free body; the 22 players are mocap bodies moved kinematically by
     the engine (design.md §3: slide-joint players were 15x slower in MJX on a GPU).
     Collision filter: only the ball (contype 1) collides; everything else has conaffinity 1
     and contype 0, so player-player, player-ground and static-static pairs are never built.
     Contacts are frictionless (condim 1): the ball slides with linear drag from the free
     joint damping (0.026 kg/s on a 0.026 kg ball = 1/s, FCP fit in soccer-models.md §3.2).
     Net walls are 0.4 m thick so a 15 m/s ball (0.3 m per 0.02 s step) cannot tunnel. -->
<mujoco model="feaso_soccer_field">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.02" integrator="Euler" solver="Newton" iterations="2" ls_iterations="4" cone="pyramidal"/>
  <default>
    <geom condim="1" contype="0" conaffinity="1" friction="0 0 0" solref="0.04 1"/>
    <default class="visual"><geom contype="0" conaffinity="0" group="2"/></default>
    <default class="player"><geom type="capsule" size="0.2 0.1" pos="0 0 0.3" contype="0" conaffinity="1"/></default>
  </default>
  <visual><global offwidth="1280" offheight="720"/></visual>
  <asset>
    <texture name="grass" type="2d" builtin="checker" rgb1="0.18 0.5 0.2" rgb2="0.2 0.55 0.22" width="300" height="300"/>
    <material name="grass" texture="grass" texrepeat="15 10"/>
    <material name="line" rgba="1 1 1 1"/>
    <material name="goal" rgba="0.95 0.95 0.95 1"/>
    <material name="net" rgba="0.9 0.9 0.9 0.35"/>
    <material name="ball" rgba="1 0.55 0 1"/>
    <material name="matLeft" rgba="0.15 0.3 0.9 1"/>
    <material name="matRight" rgba="0.9 0.15 0.15 1"/>
  </asset>
  <worldbody>
    <light name="sun" pos="0 0 20" dir="0 0 -1" directional="true"/>
    <geom name="ground" type="plane" size="18 13 0.1" material="grass"/>
    <geom name="line_top" class="visual" type="box" pos="0 10 0.001" size="15 0.025 0.001" material="line"/>
    <geom name="line_bottom" class="visual" type="box" pos="0 -10 0.001" size="15 0.025 0.001" material="line"/>
    <geom name="line_left" class="visual" type="box" pos="-15 0 0.001" size="0.025 10 0.001" material="line"/>
    <geom name="line_right" class="visual" type="box" pos="15 0 0.001" size="0.025 10 0.001" material="line"/>
    <geom name="line_half" class="visual" type="box" pos="0 0 0.001" size="0.025 10 0.001" material="line"/>
    <geom name="centre_circle" class="visual" type="cylinder" pos="0 0 0.0005" size="2 0.0005" rgba="1 1 1 0.25"/>
    <geom name="penalty_left_front" class="visual" type="box" pos="-13.200 0 0.001" size="0.025 1.95 0.001" material="line"/>
    <geom name="penalty_left_top" class="visual" type="box" pos="-14.100 1.95 0.001" size="0.9 0.025 0.001" material="line"/>
    <geom name="penalty_left_bottom" class="visual" type="box" pos="-14.100 -1.95 0.001" size="0.9 0.025 0.001" material="line"/>
    <geom name="post_left_left" type="capsule" fromto="-15 1.1 0 -15 1.1 0.85" size="0.05" material="goal"/>
    <geom name="post_left_right" type="capsule" fromto="-15 -1.1 0 -15 -1.1 0.85" size="0.05" material="goal"/>
    <geom name="crossbar_left" type="capsule" fromto="-15 -1.1 0.85 -15 1.1 0.85" size="0.05" material="goal"/>
    <geom name="net_left_back" type="box" pos="-15.80 0 0.45" size="0.2 1.5 0.45" material="net"/>
    <geom name="net_left_pos_y" type="box" pos="-15.30 1.35 0.45" size="0.3 0.2 0.45" material="net"/>
    <geom name="net_left_neg_y" type="box" pos="-15.30 -1.35 0.45" size="0.3 0.2 0.45" material="net"/>
    <geom name="penalty_right_front" class="visual" type="box" pos="13.200 0 0.001" size="0.025 1.95 0.001" material="line"/>
    <geom name="penalty_right_top" class="visual" type="box" pos="14.100 1.95 0.001" size="0.9 0.025 0.001" material="line"/>
    <geom name="penalty_right_bottom" class="visual" type="box" pos="14.100 -1.95 0.001" size="0.9 0.025 0.001" material="line"/>
    <geom name="post_right_left" type="capsule" fromto="15 1.1 0 15 1.1 0.85" size="0.05" material="goal"/>
    <geom name="post_right_right" type="capsule" fromto="15 -1.1 0 15 -1.1 0.85" size="0.05" material="goal"/>
    <geom name="crossbar_right" type="capsule" fromto="15 -1.1 0.85 15 1.1 0.85" size="0.05" material="goal"/>
    <geom name="net_right_back" type="box" pos="15.80 0 0.45" size="0.2 1.5 0.45" material="net"/>
    <geom name="net_right_pos_y" type="box" pos="15.30 1.35 0.45" size="0.3 0.2 0.45" material="net"/>
    <geom name="net_right_neg_y" type="box" pos="15.30 -1.35 0.45" size="0.3 0.2 0.45" material="net"/>
    <body name="ball" pos="0 0 0.042">
      <joint name="ball" type="free" damping="0.026"/>
      <geom name="ball" type="sphere" size="0.042" mass="0.026" contype="1" conaffinity="0" material="ball"/>
    </body>
    <body name="left_1" mocap="true" pos="-14.00 0.00 0"><geom name="left_1" class="player" material="matLeft"/></body>
    <body name="left_2" mocap="true" pos="-1.00 0.00 0"><geom name="left_2" class="player" material="matLeft"/></body>
    <body name="left_3" mocap="true" pos="-3.00 3.00 0"><geom name="left_3" class="player" material="matLeft"/></body>
    <body name="left_4" mocap="true" pos="-3.00 -3.00 0"><geom name="left_4" class="player" material="matLeft"/></body>
    <body name="left_5" mocap="true" pos="-7.00 3.00 0"><geom name="left_5" class="player" material="matLeft"/></body>
    <body name="left_6" mocap="true" pos="-7.00 -3.00 0"><geom name="left_6" class="player" material="matLeft"/></body>
    <body name="left_7" mocap="true" pos="-6.00 5.50 0"><geom name="left_7" class="player" material="matLeft"/></body>
    <body name="left_8" mocap="true" pos="-6.00 -5.50 0"><geom name="left_8" class="player" material="matLeft"/></body>
    <body name="left_9" mocap="true" pos="-11.00 3.00 0"><geom name="left_9" class="player" material="matLeft"/></body>
    <body name="left_10" mocap="true" pos="-11.00 -3.00 0"><geom name="left_10" class="player" material="matLeft"/></body>
    <body name="left_11" mocap="true" pos="-11.50 0.00 0"><geom name="left_11" class="player" material="matLeft"/></body>
    <body name="right_1" mocap="true" pos="14.00 -0.00 0"><geom name="right_1" class="player" material="matRight"/></body>
    <body name="right_2" mocap="true" pos="1.00 -0.00 0"><geom name="right_2" class="player" material="matRight"/></body>
    <body name="right_3" mocap="true" pos="3.00 -3.00 0"><geom name="right_3" class="player" material="matRight"/></body>
    <body name="right_4" mocap="true" pos="3.00 3.00 0"><geom name="right_4" class="player" material="matRight"/></body>
    <body name="right_5" mocap="true" pos="7.00 -3.00 0"><geom name="right_5" class="player" material="matRight"/></body>
    <body name="right_6" mocap="true" pos="7.00 3.00 0"><geom name="right_6" class="player" material="matRight"/></body>
    <body name="right_7" mocap="true" pos="6.00 -5.50 0"><geom name="right_7" class="player" material="matRight"/></body>
    <body name="right_8" mocap="true" pos="6.00 5.50 0"><geom name="right_8" class="player" material="matRight"/></body>
    <body name="right_9" mocap="true" pos="11.00 -3.00 0"><geom name="right_9" class="player" material="matRight"/></body>
    <body name="right_10" mocap="true" pos="11.00 3.00 0"><geom name="right_10" class="player" material="matRight"/></body>
    <body name="right_11" mocap="true" pos="11.50 -0.00 0"><geom name="right_11" class="player" material="matRight"/></body>
  </worldbody>
</mujoco>
