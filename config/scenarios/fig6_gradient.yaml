# fig6_gradient: Fig. 6 baseline: constant-parameter gradient law on the same kc(t)
# A ROS 2 params file: pass it to every node with --ros-args --params-file, or to `simulate`.
launcher:
  ros__parameters: {description: 'Fig. 6 baseline: constant-parameter gradient law on the same kc(t)',
    duration: 30.0}
/**/plant:
  ros__parameters:
    joints: [joint1]
    rate_hz: 1000.0
    model: single_mass
    mass: 1.0
    kc: [50.0]
    friction_law: time_periodic
    effort_limit: [0.0]
    kc_time_amplitudes: [5.0, 25.0]
    kc_time_switch: 4.0
    kc_time_omega: 3.141592653589793
    substeps: 10
/**/reference:
  ros__parameters:
    joints: [joint1]
    rate_hz: 1000.0
    shape: [sine]
    amplitude: [1.0]
    period: [2.0]
    offset: [0.0]
/**/estimator:
  ros__parameters:
    joints: [joint1]
    rate_hz: 1000.0
    law: gradient
    alpha: 10.0
    lambda: 10.0
    gradient_gain: 100.0
    sign_mode: intent
    khat_initial: [0.0]
    khat_max: [10000.0]
/**/controller:
  ros__parameters:
    joints: [joint1]
    rate_hz: 1000.0
    law: sliding_surface
    mass: 1.0
    alpha: 10.0
    lambda: 10.0
    sign_mode: intent
    compensate: true
    effort_limit: [0.0]
