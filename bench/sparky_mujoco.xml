<!--
  sparky_mujoco.xml - Sparky pushing its box, for MuJoCo: the benchmark's
  general-engine contender (bench/eval_mujoco.c), built to give the closed
  form's answer.  Planar motion in x-z (MuJoCo's z is the library's y).
  Masses are those of data/sparky.params (eval_mujoco.c refuses to run when
  they differ); the lengths r2, l2 and the angles phi, theta are set per
  evaluation by eval_mujoco.c (torso centre of mass and hand site).

  base:  the axle, sliding in x, carrying both wheels' mass 2 m1.  The wheels
         roll without slipping and their rotational inertia is neglected, as
         in the closed form (Eq. 3): eval_mujoco.c applies the motor torque T
         as the force T/r1 on the axle and the reaction -T on the torso.
  torso: on a free hinge at the axle (no servo): its angle is held by the
         closed loop through the box, as Eq. 6 balances it; mass m2 at r2
         along phi.  hand: a site at l2 along theta.
  box:   mass M, sliding in x on the floor (its height fixed: the floor's
         normal force F_Oy is the box's vertical balance, Eq. 8), Coulomb
         friction as the slide joint's frictionloss = mu3 F_Oy, which
         eval_mujoco.c sets from the hand's vertical force of the previous
         mj_forward (a fixed-point iteration).
  The hand holds the box through a connect equality (both force
  components free, as F_Lx and F_Ly in the push mode).  Constraints are
  made as stiff as MuJoCo allows (solimp 0.9999): the soft-constraint
  residual is then about 1e-3 m/s^2.
-->
<mujoco model="sparky-planar-equivalent">
  <option timestep="0.001" gravity="0 0 -9.81" tolerance="1e-14" iterations="100"/>
  <default>
    <equality solref="0.02 1" solimp="0.9999 0.9999 0.001 0.5 2"/>
    <joint solreffriction="0.02 1" solimpfriction="0.9999 0.9999 0.001 0.5 2"/>
  </default>
  <worldbody>
    <body name="base" pos="0 0 0.1">
      <joint name="x" type="slide" axis="1 0 0"/>
      <inertial pos="0 0 0" mass="3" diaginertia="1e-4 1e-4 1e-4"/>
      <body name="torso">
        <joint name="phi" type="hinge" axis="0 1 0"/>
        <inertial pos="0 0 0.35" mass="20" diaginertia="1e-2 1e-2 1e-2"/>
        <site name="hand" pos="0 0 0.6"/>
      </body>
    </body>
    <body name="box" pos="1 0 0.2">
      <joint name="bx" type="slide" axis="1 0 0" frictionloss="1"/>
      <inertial pos="0 0 0" mass="15" diaginertia="0.4 0.4 0.4"/>
      <site name="anchor" pos="-0.2 0 0.1"/>
    </body>
  </worldbody>
  <equality>
    <connect name="hold" site1="hand" site2="anchor"/>
  </equality>
</mujoco>
