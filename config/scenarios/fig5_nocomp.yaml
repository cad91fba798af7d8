# fig5_nocomp: Fig. 5: two-link arm, computed torque without friction compensation
# A ROS 2 params file: pass it to every node with --ros-args --params-file, or to `simulate`.
launcher:
  ros__parameters: {description: 'Fig. 5: two-link arm, computed torque without friction
      compensation', duration: 10.0}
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
    law: fixed
    khat_initial: [0.0, 0.0]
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
