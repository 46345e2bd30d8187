<!--
  sparky_mujoco.xml - Sparky, its box and the floor for MuJoCo: the model a
  user would write for a general rigid-body engine, as the benchmark's
  comparison (bench/eval_mujoco.c).  Planar motion in x-z (MuJoCo's z is the
  library's y).  Masses and lengths are those of data/sparky.params
  (eval_mujoco.c refuses to run when the masses differ from the file's).

  base:  the axle, sliding in x and z.  wheel: both wheels as one cylinder
  (mass 2 m1, radius r1) on a hinge, driven by the motor.  torso: a capsule
  from the axle, centre of mass at r2, on a hinge held at phi by a stiff
  position servo.  arm: the link to the hand at l2, on a hinge held at theta.
  box: the object, sliding in x and z and pitching, Coulomb friction mu3 on
  the floor.  Collision bits: the floor and box collide with everything
  (contype 1, conaffinity 1); the wheel and the hand (contype 2) only with
  those; the torso with nothing.
-->
<mujoco model="sparky-planar">
  <option timestep="0.001" gravity="0 0 -9.81" cone="pyramidal"/>
  <worldbody>
    <geom name="floor" type="plane" size="10 1 0.1" friction="0.9 0.005 0.0001"
          contype="1" conaffinity="1"/>
    <body name="base" pos="0 0 0.1">
      <joint name="x" type="slide" axis="1 0 0"/>
      <joint name="z" type="slide" axis="0 0 1"/>
      <!-- MuJoCo needs mass on a body with joints; 1 g stands for the axle. -->
      <inertial pos="0 0 0" mass="0.001" diaginertia="1e-6 1e-6 1e-6"/>
      <body name="wheel">
        <joint name="wheel" type="hinge" axis="0 1 0"/>
        <geom name="wheel" type="cylinder" size="0.1 0.05" euler="90 0 0" mass="3"
              contype="2" conaffinity="1" friction="0.9 0.005 0.0001"/>
      </body>
      <body name="torso">
        <joint name="phi" type="hinge" axis="0 1 0"/>
        <geom name="torso" type="capsule" fromto="0 0 0 0 0 0.7" size="0.03" mass="20"
              contype="0" conaffinity="0"/>
      </body>
      <body name="arm">
        <joint name="theta" type="hinge" axis="0 1 0"/>
        <geom name="hand" type="sphere" pos="0 0 0.6" size="0.02" mass="0.1"
              contype="2" conaffinity="1" friction="0.5 0.005 0.0001"/>
      </body>
    </body>
    <body name="box" pos="0 0 0.2">
      <joint name="bx" type="slide" axis="1 0 0"/>
      <joint name="bz" type="slide" axis="0 0 1"/>
      <joint name="bpitch" type="hinge" axis="0 1 0"/>
      <geom name="box" type="box" size="0.2 0.2 0.2" mass="15" friction="0.4 0.005 0.0001"
            contype="1" conaffinity="1"/>
    </body>
  </worldbody>
  <actuator>
    <motor name="T" joint="wheel" gear="1"/>
    <position name="hold_phi" joint="phi" kp="5000"/>
    <position name="hold_theta" joint="theta" kp="5000"/>
  </actuator>
</mujoco>
