<!-- The table arena (dm_control style: the world the robot stands in, as data): a floor, the lights, a table
     and a view camera. robot_sim.arena attaches it to the robot's model and sets the table's place and size
     (and the camera's view of it) from the scene; these are the defaults of robot_sim.scene.Table. What a
     task puts on the table (the clean-up's box) the task builds; the free objects robot_sim.arena adds.
     Collision bits (contype/conaffinity) are documented in robot_sim/arena.py: the floor and the table top
     are fixtures (1, colliding with objects and hands: 50), the legs collide with nothing. -->
<mujoco model="table arena">
  <default>
    <!-- the contact of assets/robot.xml's main default, so that every contact in the world is alike -->
    <geom solref="0.002 1" solimp="0.95 0.99 0.001"/>
  </default>

  <worldbody>
    <light name="key" pos="0.3 0.6 2.6" dir="0 -0.3 -1" diffuse="0.8 0.8 0.8" castshadow="true"/>
    <light name="fill" pos="1.5 -1.0 2.0" dir="-0.6 0.4 -0.6" diffuse="0.35 0.35 0.35" castshadow="false"/>
    <geom name="floor" type="plane" size="3 3 0.1" rgba="0.82 0.84 0.86 1" contype="1" conaffinity="50"/>
    <!-- the body's origin is the middle of the table top's upper face -->
    <body name="table" pos="0.55 0 0.75">
      <geom name="table_top" type="box" pos="0 0 -0.02" size="0.4 0.65 0.02" rgba="0.62 0.48 0.34 1"
            contype="1" conaffinity="50"/>
      <geom name="table_leg_1" type="box" pos="-0.36 -0.61 -0.375" size="0.025 0.025 0.355" rgba="0.45 0.35 0.25 1"
            contype="0" conaffinity="0"/>
      <geom name="table_leg_2" type="box" pos="-0.36 0.61 -0.375" size="0.025 0.025 0.355" rgba="0.45 0.35 0.25 1"
            contype="0" conaffinity="0"/>
      <geom name="table_leg_3" type="box" pos="0.36 -0.61 -0.375" size="0.025 0.025 0.355" rgba="0.45 0.35 0.25 1"
            contype="0" conaffinity="0"/>
      <geom name="table_leg_4" type="box" pos="0.36 0.61 -0.375" size="0.025 0.025 0.355" rgba="0.45 0.35 0.25 1"
            contype="0" conaffinity="0"/>
    </body>
    <!-- looks at the near right part of the table, from its front right corner -->
    <camera name="overview" pos="1.5 -0.85 1.5" xyaxes="0.563 0.826 0 -0.339 0.231 0.912" fovy="50"/>
  </worldbody>
</mujoco>
