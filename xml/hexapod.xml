<!--
  mjxswarm hexapod: one robot, to be attached N times into a scene with mujoco.MjSpec.

  Frame: the robot's front is its local +y axis (thesis Ch4 Eq 4.2, f = (0, 1, 0)); +x is its
  right side, +z is up.  The torso origin is the body centre; standing on its legs with all
  joints at 0, the body centre is 0.155 m above the floor and the body's underside clears it by
  0.10 m (App. A: b_IRb = 0.5224 <-> 0.1 m).  The shell top is 0.21 m high, so the 0.36 m
  step is ~1.7x the robot's height ("almost twice as high as the robot", Ch3 3.1.1).

  Joints per leg: <leg>_swing (hinge about the vertical: + swings the foot forward) and
  <leg>_lift (hinge about the leg's horizontal axis: + lifts the foot).  Legs: lf lm lr
  (left = -x side) and rf rm rr (right = +x side), front to rear.  Joint ranges and the shell
  thickness are robot variants; this file holds the `wide` range (Ch4+) and the normal shell,
  and mjxswarm.robot applies the others (`narrow`, Ch3; `thick`, Ch6) through MjSpec.

  Actuators are integrated-velocity servos: the control is a target angular velocity, the
  activation integrates it into a position set-point (clamped to the joint range so it
  cannot wind up), and a stiff PD servo tracks it.  At zero command a joint holds its angle,
  as PyBullet's velocity motors do.

  Collision classes (see xml/README.md): only the shell, the tail and the six feet collide.
  contype/conaffinity bits: 1 = world (floor, walls, step, terrain), 2 = robot body,
  4 = foot.  Body: contype 2, conaffinity 7; foot: contype 4, conaffinity 3 (no foot-foot
  pairs).  A robot's own feet are excluded from its own body with <exclude>.
-->
<mujoco model="hexapod">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="hexapod">
      <joint type="hinge" damping="0.3" armature="0.02" limited="true"/>
      <geom contype="0" conaffinity="0" group="1" density="0" rgba="0.25 0.25 0.28 1"/>
      <site group="4" rgba="1 1 0 1"/>
      <default class="body_col">
        <geom contype="2" conaffinity="7" condim="3" friction="1.0 0.005 0.0001" group="0"
              rgba="0.85 0.55 0.15 1"/>
      </default>
      <default class="foot_col">
        <geom type="sphere" size="0.025" mass="0.03" contype="4" conaffinity="3" condim="3"
              friction="1.0 0.005 0.0001" group="0" rgba="0.1 0.1 0.1 1"/>
      </default>
      <default class="leg_vis">
        <geom type="capsule" size="0.015" mass="0.05"/>
      </default>
      <default class="swing">
        <joint axis="0 0 1" range="-0.785 0.785"/>
      </default>
      <default class="lift">
        <joint axis="0 1 0" range="-0.611 1.396"/>
      </default>
      <default class="servo">
        <intvelocity kp="40" ctrlrange="-5 5" forcerange="-8 8" actrange="-0.785 0.785"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="torso" childclass="hexapod">
      <freejoint name="root"/>
      <!-- Shell: two overlapping capsules along y make a 0.19 m wide, nearly flat top that a
           climbing robot rests its body on and pushes its feet against (capsules are cheap
           in MJX collision).  The feet span 0.46 m, wider than the shell: a robot on top of
           another lies on its belly, as the thesis's stepping stones do. -->
      <geom name="shell_l" class="body_col" type="capsule" fromto="-0.04 -0.2 0 -0.04 0.2 0"
            size="0.055" mass="0.9"/>
      <geom name="shell_r" class="body_col" type="capsule" fromto="0.04 -0.2 0 0.04 0.2 0"
            size="0.055" mass="0.9"/>
      <!-- Tail: a ramp sloping down behind the robot that a follower can walk up. -->
      <geom name="tail" class="body_col" type="capsule" fromto="0 -0.2 -0.01 0 -0.34 -0.07"
            size="0.03" mass="0.1"/>
      <site name="led_front" type="sphere" pos="0 0.2 0.045" size="0.025" group="2" rgba="0 1 0.2 1"/>
      <site name="led_rear" type="sphere" pos="0 -0.2 0.045" size="0.025" group="2" rgba="1 0.1 0.1 1"/>
      <site name="camera" type="sphere" pos="0 0 0.062" size="0.015" group="4" rgba="0.2 0.2 1 1"/>
      <!-- IR / proximity sensors: the site's +z axis is the ray direction. -->
      <site name="ir_front_l" pos="-0.045 0.252 0" zaxis="-0.259 0.966 0" size="0.008"/>
      <site name="ir_front_r" pos="0.045 0.252 0" zaxis="0.259 0.966 0" size="0.008"/>
      <site name="ir_bottom" pos="0 0 -0.055" zaxis="0 0 -1" size="0.008"/>
      <site name="ir_shell_f" pos="0 0.12 0.056" zaxis="0 0.5 0.866" size="0.008"/>
      <site name="ir_shell_r" pos="0 -0.12 0.056" zaxis="0 -0.5 0.866" size="0.008"/>

      <!-- Legs: each hip (the swing joint) sits 0.03 m above the torso centre, inside the shell,
           at y = +-0.17 (front/rear) and 0 (middle), x = +-0.09.  Front and rear coxae are
           turned 30 deg towards the front/rear (a radial hexapod), so a front foot reaches
           0.41 m ahead of the centre, 0.16 m past the shell's nose.  The lift link is
           0.22 m long and points 46.7 deg below the horizontal at lift 0, which puts the foot
           0.155 m below the torso centre; lift + raises the foot, to 0.15 m above the centre
           at the `wide` limit of 80 deg (a foot can step onto another robot's shell top).
           Left legs (-x side): swing axis -z and lift axis +y make + forward / + up; right
           legs (+x side): swing axis +z and lift axis -y.  Geometry: xml/README.md. -->
      <body name="lf_coxa" pos="-0.09 0.17 0.03" euler="0 0 -0.523599">
        <joint name="lf_swing" class="swing" axis="0 0 -1"/>
        <geom class="leg_vis" fromto="0 0 0 -0.04 0 0"/>
        <body name="lf_leg" pos="-0.04 0 0">
          <joint name="lf_lift" class="lift" axis="0 1 0"/>
          <geom class="leg_vis" fromto="0 0 0 -0.15100 0 -0.16000"/>
          <geom name="lf_foot" class="foot_col" pos="-0.15100 0 -0.16000"/>
          <site name="lf_touch" type="sphere" pos="-0.15100 0 -0.16000" size="0.03"/>
        </body>
      </body>
      <body name="lm_coxa" pos="-0.09 0 0.03" euler="0 0 -0.000000">
        <joint name="lm_swing" class="swing" axis="0 0 -1"/>
        <geom class="leg_vis" fromto="0 0 0 -0.04 0 0"/>
        <body name="lm_leg" pos="-0.04 0 0">
          <joint name="lm_lift" class="lift" axis="0 1 0"/>
          <geom class="leg_vis" fromto="0 0 0 -0.15100 0 -0.16000"/>
          <geom name="lm_foot" class="foot_col" pos="-0.15100 0 -0.16000"/>
          <site name="lm_touch" type="sphere" pos="-0.15100 0 -0.16000" size="0.03"/>
        </body>
      </body>
      <body name="lr_coxa" pos="-0.09 -0.17 0.03" euler="0 0 0.523599">
        <joint name="lr_swing" class="swing" axis="0 0 -1"/>
        <geom class="leg_vis" fromto="0 0 0 -0.04 0 0"/>
        <body name="lr_leg" pos="-0.04 0 0">
          <joint name="lr_lift" class="lift" axis="0 1 0"/>
          <geom class="leg_vis" fromto="0 0 0 -0.15100 0 -0.16000"/>
          <geom name="lr_foot" class="foot_col" pos="-0.15100 0 -0.16000"/>
          <site name="lr_touch" type="sphere" pos="-0.15100 0 -0.16000" size="0.03"/>
        </body>
      </body>
      <body name="rf_coxa" pos="0.09 0.17 0.03" euler="0 0 0.523599">
        <joint name="rf_swing" class="swing" axis="0 0 1"/>
        <geom class="leg_vis" fromto="0 0 0 0.04 0 0"/>
        <body name="rf_leg" pos="0.04 0 0">
          <joint name="rf_lift" class="lift" axis="0 -1 0"/>
          <geom class="leg_vis" fromto="0 0 0 0.15100 0 -0.16000"/>
          <geom name="rf_foot" class="foot_col" pos="0.15100 0 -0.16000"/>
          <site name="rf_touch" type="sphere" pos="0.15100 0 -0.16000" size="0.03"/>
        </body>
      </body>
      <body name="rm_coxa" pos="0.09 0 0.03" euler="0 0 0.000000">
        <joint name="rm_swing" class="swing" axis="0 0 1"/>
        <geom class="leg_vis" fromto="0 0 0 0.04 0 0"/>
        <body name="rm_leg" pos="0.04 0 0">
          <joint name="rm_lift" class="lift" axis="0 -1 0"/>
          <geom class="leg_vis" fromto="0 0 0 0.15100 0 -0.16000"/>
          <geom name="rm_foot" class="foot_col" pos="0.15100 0 -0.16000"/>
          <site name="rm_touch" type="sphere" pos="0.15100 0 -0.16000" size="0.03"/>
        </body>
      </body>
      <body name="rr_coxa" pos="0.09 -0.17 0.03" euler="0 0 -0.523599">
        <joint name="rr_swing" class="swing" axis="0 0 1"/>
        <geom class="leg_vis" fromto="0 0 0 0.04 0 0"/>
        <body name="rr_leg" pos="0.04 0 0">
          <joint name="rr_lift" class="lift" axis="0 -1 0"/>
          <geom class="leg_vis" fromto="0 0 0 0.15100 0 -0.16000"/>
          <geom name="rr_foot" class="foot_col" pos="0.15100 0 -0.16000"/>
          <site name="rr_touch" type="sphere" pos="0.15100 0 -0.16000" size="0.03"/>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <exclude body1="torso" body2="lf_leg"/>
    <exclude body1="torso" body2="lm_leg"/>
    <exclude body1="torso" body2="lr_leg"/>
    <exclude body1="torso" body2="rf_leg"/>
    <exclude body1="torso" body2="rm_leg"/>
    <exclude body1="torso" body2="rr_leg"/>
  </contact>

  <actuator>
    <intvelocity name="lf_swing" joint="lf_swing" class="servo"/>
    <intvelocity name="lf_lift" joint="lf_lift" class="servo" actrange="-0.611 1.396"/>
    <intvelocity name="lm_swing" joint="lm_swing" class="servo"/>
    <intvelocity name="lm_lift" joint="lm_lift" class="servo" actrange="-0.611 1.396"/>
    <intvelocity name="lr_swing" joint="lr_swing" class="servo"/>
    <intvelocity name="lr_lift" joint="lr_lift" class="servo" actrange="-0.611 1.396"/>
    <intvelocity name="rf_swing" joint="rf_swing" class="servo"/>
    <intvelocity name="rf_lift" joint="rf_lift" class="servo" actrange="-0.611 1.396"/>
    <intvelocity name="rm_swing" joint="rm_swing" class="servo"/>
    <intvelocity name="rm_lift" joint="rm_lift" class="servo" actrange="-0.611 1.396"/>
    <intvelocity name="rr_swing" joint="rr_swing" class="servo"/>
    <intvelocity name="rr_lift" joint="rr_lift" class="servo" actrange="-0.611 1.396"/>
  </actuator>

  <!-- Touch: one contact sensor per foot counting the foot's penetrating contacts (both MJX
       backends compute it; mjxswarm.sensors turns it into the binary touch input). -->
  <sensor>
    <contact name="lf_contact" geom1="lf_foot" data="found"/>
    <contact name="lm_contact" geom1="lm_foot" data="found"/>
    <contact name="lr_contact" geom1="lr_foot" data="found"/>
    <contact name="rf_contact" geom1="rf_foot" data="found"/>
    <contact name="rm_contact" geom1="rm_foot" data="found"/>
    <contact name="rr_contact" geom1="rr_foot" data="found"/>
  </sensor>
</mujoco>
