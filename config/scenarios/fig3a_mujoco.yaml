# fig3a_mujoco: Fig. 3a/b on MuJoCo: the 1-DoF slider MJCF (config/models/slider.xml, 1 kg, frictionloss 50), exponential estimator k=135 mu=1, square wave A=1; tight MuJoCo friction (noslip, friction_timeconst) and v_eps 1e-3 m/s (docs/MUJOCO.md)
# A ROS 2 params file: pass it to every node with --ros-args --params-file, or to `simulate`.
launcher:
  ros__parameters: {description: 'Fig. 3a/b on MuJoCo: the slider MJCF (1 kg, frictionloss 50),
      exponential estimator k=135 mu=1, square wave A=1', duration: 10.0}
/**/plant:
  ros__parameters:
    joints: [joint1]
    rate_hz: 1000.0
    backend: mujoco
    model_file: models/slider.xml
    noslip_iterations: 10
    friction_timeconst: 0.0002
    effort_limit: [0.0]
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
    k: [135.0]
    mu: [1.0]
    sign_mode: intent
    khat_initial: [0.0]
    khat_max: [10000.0]
    v_eps: [0.001]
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
    v_eps: [0.001]
