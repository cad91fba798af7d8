<!-- The paper's two-link planar arm (eqs. 30-33): point masses m1 = 2 kg, m2 = 1 kg at the
     link ends, l1 = 2 m, l2 = 1 m, gravity 9.81 m/s^2 along -y, hinge axes along z, dry
     friction (frictionloss) 500 N m on joint1 and 100 N m on joint2, no damping. -->
<mujoco model="two_link">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option gravity="0 -9.81 0" timestep="0.0001" integrator="Euler"/>
  <default>
    <geom contype="0" conaffinity="0" rgba="0.4 0.6 0.8 1"/>
  </default>
  <worldbody>
    <body name="link1" pos="0 0 0">
      <joint name="joint1" type="hinge" axis="0 0 1" frictionloss="500"/>
      <inertial pos="2 0 0" mass="2" diaginertia="1e-12 1e-12 1e-12"/>
      <geom type="capsule" fromto="0 0 0 2 0 0" size="0.05"/>
      <body name="link2" pos="2 0 0">
        <joint name="joint2" type="hinge" axis="0 0 1" frictionloss="100"/>
        <inertial pos="1 0 0" mass="1" diaginertia="1e-12 1e-12 1e-12"/>
        <geom type="capsule" fromto="0 0 0 1 0 0" size="0.04"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="joint1" joint="joint1"/>
    <motor name="joint2" joint="joint2"/>
  </actuator>
</mujoco>
