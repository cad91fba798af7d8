# fig3a_encoder (ours): fig3a seen through a linear encoder of 10 um (1e-5 m) counts, the
# velocity a finite difference of counts at 1 kHz (a velocity quantum of 0.01 m/s), as a
# drive on a linear stage with an incremental optical scale reports it.  Recommended settings
# (README, "Real sensors"): the estimator pairs the difference velocity with the mean of the
# last two efforts (velocity_estimate: difference), counts |v| < 0.03 m/s (three quanta) as
# rest, and learns with k = 40 (the quantum moves khat by g'(|v|) * 0.01); the controller
# takes the same dead zone and keeps its direction at rest for pushes under 0.1 N.
# A ROS 2 params file: pass it to every node with --ros-args --params-file, or to `simulate`.
launcher:
  ros__parameters: {description: 'fig3a through a 1e-5 m encoder with finite-difference velocity,
      recommended settings', duration: 10.0}
/**/plant:
  ros__parameters:
    joints: [joint1]
    rate_hz: 1000.0
    model: single_mass
    mass: 1.0
    kc: [50.0]
    friction_law: constant
    effort_limit: [0.0]
    sensor_resolution: [1.0e-05]
    sensor_velocity: difference
/**/reference:
  ros__parameters:
    joints: [joint1]
    rate_hz: 1000.0
    shape: [square]
    amplitude: [1.0]
    period: [2.0]
    offset: [0.0]
/**/estimator:
  ros__parameters:
    joints: [joint1]
    rate_hz: 1000.0
    law: lyapunov
    model: single_mass
    mass: 1.0
    shape: [exponential]
    k: [40.0]
    mu: [1.0]
    sign_mode: intent
    khat_initial: [0.0]
    khat_max: [10000.0]
    velocity_estimate: difference
    v_eps: [0.03]
/**/controller:
  ros__parameters:
    joints: [joint1]
    rate_hz: 1000.0
    law: feedback_linearization
    g1: [200.0]
    g2: [20.0]
    sign_mode: intent
    compensate: true
    effort_limit: [0.0]
    v_eps: [0.03]
    rest_push_min: 0.1
