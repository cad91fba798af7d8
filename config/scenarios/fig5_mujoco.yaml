# fig5_mujoco: Fig. 5 on MuJoCo: the paper's two-link arm as MJCF (config/models/two_link.xml, frictionloss 500 / 100), M and V + G from the same MJCF; tight MuJoCo friction (noslip, friction_timeconst) and v_eps 1e-3 rad/s (docs/MUJOCO.md)
# A ROS 2 params file: pass it to every node with --ros-args --params-file, or to `simulate`.
launcher:
  ros__parameters: {description: 'Fig. 5 on MuJoCo: the two-link arm MJCF (frictionloss 500 / 100),
      coupled exponential estimator k=(10, 100), mu=1, computed torque, M and V + G from the MJCF', duration: 10.0}
/**/plant:
  ros__parameters:
    joints: [joint1, joint2]
    rate_hz: 1000.0
    backend: mujoco
    model_file: models/two_link.xml
    noslip_iterations: 10
    friction_timeconst: 0.0002
    effort_limit: [0.0]
    substeps: 10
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
    k: [10.0, 100.0]
    mu: [1.0, 1.0]
    coupled: true
    sign_mode: intent
    khat_initial: [0.0, 0.0]
    khat_max: [10000.0, 10000.0]
    v_eps: [0.001, 0.001]
    model_source: mujoco
    model_file: models/two_link.xml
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
    v_eps: [0.001, 0.001]
    model_source: mujoco
    model_file: models/two_link.xml
