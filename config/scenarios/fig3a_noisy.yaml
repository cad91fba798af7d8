# fig3a_noisy (ours): fig3a (kc = 50, A = 1) with white noise of 0.02 m/s standard deviation
# on the reported velocity, as an analog tachometer or a velocity observer gives it (seeded:
# the same run every time).  Recommended settings (README, "Real sensors"): a dead zone of
# 0.08 m/s (4 standard deviations) in the estimator and the controller; k = 40 with mu = 0.3
# (khat moves by g'(|v|) = k mu exp(-mu |v|) times the noise: k mu = 12 keeps that near 0.5 %
# of this light friction, where fig3e_noisy's k mu = 30 gives 6.6 %); the controller keeps its
# direction at rest for pushes under 0.07 N.
# A ROS 2 params file: pass it to every node with --ros-args --params-file, or to `simulate`.
launcher:
  ros__parameters: {description: 'fig3a with 0.02 m/s velocity noise, recommended settings', duration: 10.0}
/**/plant:
  ros__parameters:
    joints: [joint1]
    rate_hz: 1000.0
    model: single_mass
    mass: 1.0
    kc: [50.0]
    friction_law: constant
    effort_limit: [0.0]
    sensor_velocity_noise: [0.02]
    sensor_seed: 1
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
    mu: [0.3]
    sign_mode: intent
    khat_initial: [0.0]
    khat_max: [10000.0]
    v_eps: [0.08]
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
    v_eps: [0.08]
    rest_push_min: 0.07
