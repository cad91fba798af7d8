# Two independent unit masses (single_mass model, one per joint) with different Coulomb
# levels and references, so that a command or a state taken by position instead of by name
# shows in every column.  Used by the joint-order tests (test/core/test_command_order.py,
# test/launch/test_lockstep.py); plant_joints_reversed.yaml lists the plant's joints in the
# other order.
launcher:
  ros__parameters: {description: 'two unit masses, kc 50 and 20, square waves', duration: 2.0}
/**/plant:
  ros__parameters:
    joints: [wrist, elbow]
    rate_hz: 1000.0
    model: single_mass
    mass: 1.0
    kc: [50.0, 20.0]
    friction_law: constant
    effort_limit: [0.0]
/**/reference:
  ros__parameters:
    joints: [wrist, elbow]
    rate_hz: 1000.0
    shape: [square, square]
    amplitude: [1.0, 0.5]
    period: [2.0, 1.5]
    offset: [0.0, 0.2]
/**/estimator:
  ros__parameters:
    joints: [wrist, elbow]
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
    joints: [wrist, elbow]
    rate_hz: 1000.0
    law: feedback_linearization
    g1: [200.0]
    g2: [20.0]
    sign_mode: intent
    compensate: true
    effort_limit: [0.0]
