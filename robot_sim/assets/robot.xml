<!-- A bimanual robot of primitives: fixed torso, head camera, two 7-DoF arms with parallel-jaw grippers.
     Frame: x forward, y left, z up. The world it stands in (floor, lights, table: assets/arena.xml) is attached
     to it by robot_sim.arena, which also adds the scene's objects; a task adds its own fixtures (the clean-up's box).
     Collision bits (contype/conaffinity, documented in robot_sim/arena.py): the arms collide with each other,
     never with themselves; the hands (palm and pads) also with the table, the box and the objects; the
     torso and head collide with nothing.
     Robot geoms are in group 1 so that the head camera's rays can leave them out. -->
<mujoco model="bimanual">
  <compiler angle="radian" autolimits="true"/>
  <!-- 1 ms steps: a contact's time constant cannot be below two steps, and at 2 ms steps (solref 0.004)
       finger pads striking at about 2 m/s sank 3-7 mm into what they gripped -->
  <option timestep="0.001" integrator="implicitfast" cone="elliptic" impratio="10"/>
  <visual>
    <quality shadowsize="1024"/>
    <global offwidth="640" offheight="480"/>
  </visual>

  <default>
    <!-- every contact in the world (the arena repeats it; the objects and a task's fixtures are added under it):
         the stiffest stable time constant (two steps), critically damped, and an impedance of 0.95-0.99
         within 1 mm: what rests sinks a few tenths of a millimetre, a 2 kg box landing at 3 m/s 0.7 mm -->
    <geom solref="0.002 1" solimp="0.95 0.99 0.001"/>
    <default class="robot">
      <geom group="1" contype="0" conaffinity="0" rgba="0.72 0.74 0.78 1" density="800"/>
      <joint damping="4" armature="0.05"/>
      <!-- servo targets are limited to the joint's range -->
      <position kp="600" kv="40" forcerange="-150 150" inheritrange="1"/>
      <default class="hand">
        <geom rgba="0.25 0.27 0.3 1" density="600"/>
      </default>
      <default class="finger">
        <joint type="slide" range="0 0.105" damping="10" armature="0.01"/>
        <!-- friction grasp: stiff servo whose target lies inside the object, force capped (50 N: with the
             stiff contacts, 30 N let a 3 kg box creep 2.5 cm along the pads when carried at full reach) -->
        <position kp="800" kv="20" forcerange="-50 50" ctrlrange="0 0.105"/>
        <geom type="box" condim="4" friction="1.5 0.02 0.001"
              rgba="0.15 0.15 0.17 1" density="600"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="torso" childclass="robot">
      <geom name="pedestal" type="cylinder" pos="-0.05 0 0.35" size="0.14 0.35"/>
      <geom name="chest" type="box" pos="-0.02 0 1.0" size="0.11 0.2 0.23" rgba="0.35 0.45 0.65 1"/>
      <body name="head" pos="-0.05 0 1.33">
        <geom name="neck" type="cylinder" pos="0 0 -0.1" size="0.035 0.05"/>
        <geom name="skull" type="box" size="0.07 0.09 0.07" rgba="0.35 0.45 0.65 1"/>
        <!-- looks at the middle of the table: along (0.58, 0, -0.62) -->
        <camera name="head" pos="0.06 0 0.08" xyaxes="0 -1 0 0.730 0 0.683" fovy="60"/>
      </body>

      <!-- right arm: j1 shoulder pitch, j2 shoulder yaw, j3 upper-arm roll, j4 elbow,
           j5 forearm roll, j6 wrist pitch, j7 hand roll; zero pose points forward along x -->
      <body name="r_shoulder" pos="0.10 -0.24 1.22" gravcomp="1">
        <joint name="r_j1" axis="0 1 0" range="-1.0 2.0"/>
        <geom name="r_shoulder" type="sphere" size="0.055" contype="4" conaffinity="40"/>
        <body name="r_shoulder_yaw" gravcomp="1">
          <inertial pos="0 0 0" mass="0.2" diaginertia="2e-4 2e-4 2e-4"/>
          <joint name="r_j2" axis="0 0 1" range="-1.6 1.2"/>
          <body name="r_upper_arm" gravcomp="1">
            <joint name="r_j3" axis="1 0 0" range="-2.2 2.2"/>
            <geom name="r_upper_arm" type="capsule" fromto="0 0 0 0.36 0 0" size="0.04" contype="4" conaffinity="40"/>
            <body name="r_forearm" pos="0.36 0 0" gravcomp="1">
              <joint name="r_j4" axis="0 1 0" range="-2.6 0.1"/>
              <geom name="r_forearm" type="capsule" fromto="0 0 0 0.34 0 0" size="0.035" contype="4" conaffinity="40"/>
              <body name="r_wrist" pos="0.34 0 0" gravcomp="1">
                <joint name="r_j5" axis="1 0 0" range="-2.6 2.6"/>
                <geom name="r_wrist" type="sphere" size="0.035" contype="4" conaffinity="40"/>
                <body name="r_wrist_pitch" gravcomp="1">
                  <inertial pos="0 0 0" mass="0.2" diaginertia="2e-4 2e-4 2e-4"/>
                  <joint name="r_j6" axis="0 1 0" range="-2.2 2.2"/>
                  <body name="r_hand" gravcomp="1" childclass="hand">
                    <joint name="r_j7" axis="1 0 0" range="-3.1 3.1"/>
                    <geom name="r_palm" type="box" pos="0.03 0 0" size="0.02 0.125 0.025" contype="16" conaffinity="43"/>
                    <site name="r_grip" pos="0.11 0 0" size="0.01" group="1" rgba="1 0.3 0.3 0.6"/>
                    <body name="r_finger_l" pos="0.09 0 0" gravcomp="1">
                      <joint name="r_finger_l" class="finger" axis="0 1 0"/>
                      <geom name="r_pad_l" class="finger" pos="0 0.006 0" size="0.04 0.006 0.015" contype="16" conaffinity="43"/>
                    </body>
                    <body name="r_finger_r" pos="0.09 0 0" gravcomp="1">
                      <joint name="r_finger_r" class="finger" axis="0 -1 0"/>
                      <geom name="r_pad_r" class="finger" pos="0 -0.006 0" size="0.04 0.006 0.015" contype="16" conaffinity="43"/>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>

      <!-- left arm: the mirror image of the right one -->
      <body name="l_shoulder" pos="0.10 0.24 1.22" gravcomp="1">
        <joint name="l_j1" axis="0 1 0" range="-1.0 2.0"/>
        <geom name="l_shoulder" type="sphere" size="0.055" contype="8" conaffinity="20"/>
        <body name="l_shoulder_yaw" gravcomp="1">
          <inertial pos="0 0 0" mass="0.2" diaginertia="2e-4 2e-4 2e-4"/>
          <joint name="l_j2" axis="0 0 1" range="-1.2 1.6"/>
          <body name="l_upper_arm" gravcomp="1">
            <joint name="l_j3" axis="1 0 0" range="-2.2 2.2"/>
            <geom name="l_upper_arm" type="capsule" fromto="0 0 0 0.36 0 0" size="0.04" contype="8" conaffinity="20"/>
            <body name="l_forearm" pos="0.36 0 0" gravcomp="1">
              <joint name="l_j4" axis="0 1 0" range="-2.6 0.1"/>
              <geom name="l_forearm" type="capsule" fromto="0 0 0 0.34 0 0" size="0.035" contype="8" conaffinity="20"/>
              <body name="l_wrist" pos="0.34 0 0" gravcomp="1">
                <joint name="l_j5" axis="1 0 0" range="-2.6 2.6"/>
                <geom name="l_wrist" type="sphere" size="0.035" contype="8" conaffinity="20"/>
                <body name="l_wrist_pitch" gravcomp="1">
                  <inertial pos="0 0 0" mass="0.2" diaginertia="2e-4 2e-4 2e-4"/>
                  <joint name="l_j6" axis="0 1 0" range="-2.2 2.2"/>
                  <body name="l_hand" gravcomp="1" childclass="hand">
                    <joint name="l_j7" axis="1 0 0" range="-3.1 3.1"/>
                    <geom name="l_palm" type="box" pos="0.03 0 0" size="0.02 0.125 0.025" contype="32" conaffinity="23"/>
                    <site name="l_grip" pos="0.11 0 0" size="0.01" group="1" rgba="1 0.3 0.3 0.6"/>
                    <body name="l_finger_l" pos="0.09 0 0" gravcomp="1">
                      <joint name="l_finger_l" class="finger" axis="0 1 0"/>
                      <geom name="l_pad_l" class="finger" pos="0 0.006 0" size="0.04 0.006 0.015" contype="32" conaffinity="23"/>
                    </body>
                    <body name="l_finger_r" pos="0.09 0 0" gravcomp="1">
                      <joint name="l_finger_r" class="finger" axis="0 -1 0"/>
                      <geom name="l_pad_r" class="finger" pos="0 -0.006 0" size="0.04 0.006 0.015" contype="32" conaffinity="23"/>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <!-- qpos and ctrl: right arm j1..j7, its two fingers, then the left arm and its fingers (mirrored);
       the fingers half open (0.05 m each). The world adds the scene's objects after these joints. -->
  <keyframe>
    <!-- the ready posture (and the IK's null-space target): grippers pointing down at (0.45, -+0.32, 0.92),
         upper arms hanging, forearms raised forward -->
    <key name="ready"
         qpos="1.42 -0.12 0.16 -1.90 0.10 2.07 -0.13 0.05 0.05  1.42 0.12 -0.16 -1.90 -0.10 2.07 0.13 0.05 0.05"
         ctrl="1.42 -0.12 0.16 -1.90 0.10 2.07 -0.13 0.05 0.05  1.42 0.12 -0.16 -1.90 -0.10 2.07 0.13 0.05 0.05"/>
    <!-- the park posture, where the arms start and an idle arm waits out of the other's way: grippers
         pointing down at (0.22, -+0.48, 0.97), beside the torso, over the near edge of the table -->
    <key name="park"
         qpos="1.941 -0.264 0.910 -2.249 0.543 2.143 -0.537 0.05 0.05  1.941 0.264 -0.910 -2.249 -0.543 2.143 0.537 0.05 0.05"
         ctrl="1.941 -0.264 0.910 -2.249 0.543 2.143 -0.537 0.05 0.05  1.941 0.264 -0.910 -2.249 -0.543 2.143 0.537 0.05 0.05"/>
  </keyframe>

  <actuator>
    <position name="r_j1" class="robot" joint="r_j1"/>
    <position name="r_j2" class="robot" joint="r_j2"/>
    <position name="r_j3" class="robot" joint="r_j3"/>
    <position name="r_j4" class="robot" joint="r_j4"/>
    <position name="r_j5" class="robot" joint="r_j5" kp="200" kv="10"/>
    <position name="r_j6" class="robot" joint="r_j6" kp="200" kv="10"/>
    <position name="r_j7" class="robot" joint="r_j7" kp="200" kv="10"/>
    <position name="r_finger_l" class="finger" joint="r_finger_l"/>
    <position name="r_finger_r" class="finger" joint="r_finger_r"/>
    <position name="l_j1" class="robot" joint="l_j1"/>
    <position name="l_j2" class="robot" joint="l_j2"/>
    <position name="l_j3" class="robot" joint="l_j3"/>
    <position name="l_j4" class="robot" joint="l_j4"/>
    <position name="l_j5" class="robot" joint="l_j5" kp="200" kv="10"/>
    <position name="l_j6" class="robot" joint="l_j6" kp="200" kv="10"/>
    <position name="l_j7" class="robot" joint="l_j7" kp="200" kv="10"/>
    <position name="l_finger_l" class="finger" joint="l_finger_l"/>
    <position name="l_finger_r" class="finger" joint="l_finger_r"/>
  </actuator>
</mujoco>
