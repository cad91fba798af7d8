<!-- A 1-DoF slider: a 1 kg mass on a slide joint along x, dry friction (frictionloss) 50 N,
     no damping; gravity acts along -z and does not load the joint (the paper's single
     mass, fig. 3). -->
<mujoco model="slider">
  <compiler inertiafromgeom="false"/>
  <option timestep="0.0001" integrator="Euler"/>
  <default>
    <geom contype="0" conaffinity="0" rgba="0.8 0.5 0.3 1"/>
  </default>
  <worldbody>
    <body name="cart">
      <joint name="joint1" type="slide" axis="1 0 0" frictionloss="50"/>
      <inertial pos="0 0 0" mass="1" diaginertia="1e-3 1e-3 1e-3"/>
      <geom type="box" size="0.1 0.05 0.05"/>
    </body>
  </worldbody>
  <actuator>
    <motor name="joint1" joint="joint1"/>
  </actuator>
</mujoco>
