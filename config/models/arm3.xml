<!-- A 3-joint spatial arm written for adaptive_friction_ros: a turntable (base_yaw, about z)
     carrying a shoulder and an elbow (both about y) with 0.5 m and 0.4 m links.
     Masses: turntable 2 kg (a 0.1 m disc, Izz 0.01 kg m^2), upper arm 3 kg (uniform rod,
     centre 0.25 m out), forearm with its load 1.5 kg (uniform rod, centre 0.2 m out).
     Gravity 9.81 m/s^2 along -z.  Dry friction (frictionloss): base_yaw 8 N m, shoulder
     15 N m, elbow 5 N m; no damping, no armature.  A plain motor drives each joint. -->
<mujoco model="arm3">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option gravity="0 0 -9.81" timestep="0.0001" integrator="Euler"/>
  <default>
    <geom contype="0" conaffinity="0" rgba="0.5 0.7 0.5 1"/>
  </default>
  <worldbody>
    <body name="turntable" pos="0 0 0">
      <joint name="base_yaw" type="hinge" axis="0 0 1" frictionloss="8"/>
      <inertial pos="0 0 0" mass="2" diaginertia="0.005 0.005 0.01"/>
      <geom type="cylinder" size="0.1 0.02"/>
      <body name="upper_arm" pos="0 0 0.3">
        <joint name="shoulder" type="hinge" axis="0 1 0" frictionloss="15"/>
        <inertial pos="0.25 0 0" mass="3" diaginertia="0.0015 0.0625 0.0625"/>
        <geom type="capsule" fromto="0 0 0 0.5 0 0" size="0.04"/>
        <body name="forearm" pos="0.5 0 0">
          <joint name="elbow" type="hinge" axis="0 1 0" frictionloss="5"/>
          <inertial pos="0.2 0 0" mass="1.5" diaginertia="0.0006 0.02 0.02"/>
          <geom type="capsule" fromto="0 0 0 0.4 0 0" size="0.03"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="base_yaw" joint="base_yaw"/>
    <motor name="shoulder" joint="shoulder"/>
    <motor name="elbow" joint="elbow"/>
  </actuator>
</mujoco>
