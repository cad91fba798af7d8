# fig8: Fig. 8: state-periodic law (table over x mod 1) P=100, kc(x) = 50 + 5 sin 2pi x + 2 sin 4pi x + sin 6pi x
# A ROS 2 params file: pass it to every node with --ros-args --params-file, or to `simulate`.
launcher:
  ros__parameters: {description: 'Fig. 8: state-periodic law (table over x mod 1) P=100, kc(x) = 50 +
      5 sin 2pi x + 2 sin 4pi x + sin 6pi x', duration: 30.0}
/**/plant:
  ros__parameters:
    joints: [joint1]
    rate_hz: 1000.0
    model: single_mass
    mass: 1.0
    kc: [50.0]
    friction_law: position_periodic
    effort_limit: [0.0]
    kc_position_harmonics: [5.0, 2.0, 1.0]
    kc_position_period: 1.0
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
    law: state_periodic
    alpha: 10.0
    lambda: 10.0
    gain_P: 100.0
    cell_size: 0.005
    position_period: 1.0
    sign_mode: intent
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
