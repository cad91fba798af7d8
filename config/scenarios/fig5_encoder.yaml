# fig5_encoder (ours): the two-link arm (fig5_fast: k1 = 150) seen through rotary encoders of
# 2^16 counts per revolution (9.587e-05 rad) on both joints, the velocity a finite difference
# of counts at 1 kHz (a velocity quantum of 0.0959 rad/s), as a joint drive with a 16-bit
# absolute encoder reports it.  Recommended settings (README, "Real sensors"): the estimator
# pairs the difference velocity with the mean of the last two efforts, counts |v| below 1.5
# quanta (0.1438 rad/s) as rest, and takes mu = 0.35 / 0.1 (at mu = 1 a velocity quantum at
# low speed moves khat by k mu = 150 / 100 times 0.0959, 3-10 % of kc); the controller takes
# the same dead zone and keeps its direction at rest for pushes under 0.1 N m.
# A ROS 2 params file: pass it to every node with --ros-args --params-file, or to `simulate`.
launcher:
  ros__parameters: {description: 'Two-link arm (k1 = 150) through 2^16-count encoders
      with finite-difference velocity, recommended settings', duration: 10.0}
/**/plant:
  ros__parameters:
    joints: [joint1, joint2]
    rate_hz: 1000.0
    kc: [500.0, 100.0]
    friction_law: constant
    effort_limit: [0.0]
    substeps: 10
    model: two_link
    link_masses: [2.0, 1.0]
    link_lengths: [2.0, 1.0]
    gravity: 9.81
    sensor_resolution: [9.587379924285257e-05, 9.587379924285257e-05]
    sensor_velocity: difference
/**/reference:
  ros__parameters:
    joints: [joint1, joint2]
    rate_hz: 1000.0
    shape: [sine, sine]
    amplitude: [1.0, 5.0]
    period: [2.0, 2.0]
    offset: [0.0, 0.0]
/**/estimator:
  ros__parameters:
    joints: [joint1, joint2]
    rate_hz: 1000.0
    law: lyapunov
    shape: [exponential, exponential]
    k: [150.0, 100.0]
    mu: [0.35, 0.1]
    coupled: true
    sign_mode: intent
    khat_initial: [0.0, 0.0]
    khat_max: [10000.0, 10000.0]
    model: two_link
    link_masses: [2.0, 1.0]
    link_lengths: [2.0, 1.0]
    gravity: 9.81
    velocity_estimate: difference
    v_eps: [0.14381069886427886, 0.14381069886427886]
/**/controller:
  ros__parameters:
    joints: [joint1, joint2]
    rate_hz: 1000.0
    law: computed_torque
    kp: [200.0, 200.0]
    kv: [20.0, 20.0]
    sign_mode: intent
    compensate: true
    effort_limit: [0.0, 0.0]
    model: two_link
    link_masses: [2.0, 1.0]
    link_lengths: [2.0, 1.0]
    gravity: 9.81
    v_eps: [0.14381069886427886, 0.14381069886427886]
    rest_push_min: 0.1
