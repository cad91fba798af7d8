# fig3e: Fig. 3e/f: proposed exponential estimator k=135 mu=1, kc=500, square wave A=1 (starts stuck)
# A ROS 2 params file: pass it to every node with --ros-args --params-file, or to `simulate`.
launcher:
  ros__parameters: {description: 'Fig. 3e/f: proposed exponential estimator k=135 mu=1, kc=500, square
      wave A=1 (starts stuck)', duration: 10.0}
/**/plant:
  ros__parameters:
    joints: [joint1]
    rate_hz: 1000.0
    model: single_mass
    mass: 1.0
    kc: [500.0]
    friction_law: constant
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
