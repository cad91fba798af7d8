# arm3_mujoco: a 3-joint spatial arm on MuJoCo (config/models/arm3.xml: frictionloss 8 / 15 / 5 N m), coupled exponential estimator k = 20 each, v_eps 1e-3 rad/s, computed torque, M and V + G from the MJCF
# A ROS 2 params file: pass it to every node with --ros-args --params-file, or to `simulate`.
launcher:
  ros__parameters: {description: '3-joint arm on MuJoCo (base_yaw, shoulder, elbow; frictionloss 8 / 15 / 5
      N m): coupled exponential estimator k=20 mu=1 per joint, v_eps 1e-3 rad/s, computed torque Kp 200 Kv 20', duration: 10.0}
/**/plant:
  ros__parameters:
    joints: [base_yaw, shoulder, elbow]
    rate_hz: 1000.0
    backend: mujoco
    model_file: models/arm3.xml
    noslip_iterations: 10
    friction_timeconst: 0.0002
    effort_limit: [0.0]
    substeps: 10
/**/reference:
  ros__parameters:
    joints: [base_yaw, shoulder, elbow]
    rate_hz: 1000.0
    shape: [sine, sine, sine]
    amplitude: [0.8, 0.5, 0.8]
    period: [2.0, 2.5, 3.0]
    offset: [0.0, 0.3, -0.4]
/**/estimator:
  ros__parameters:
    joints: [base_yaw, shoulder, elbow]
    rate_hz: 1000.0
    law: lyapunov
    shape: [exponential, exponential, exponential]
    k: [20.0, 20.0, 20.0]
    mu: [1.0, 1.0, 1.0]
    coupled: true
    sign_mode: intent
    khat_initial: [0.0, 0.0, 0.0]
    khat_max: [10000.0, 10000.0, 10000.0]
    v_eps: [0.001, 0.001, 0.001]
    model_source: mujoco
    model_file: models/arm3.xml
/**/controller:
  ros__parameters:
    joints: [base_yaw, shoulder, elbow]
    rate_hz: 1000.0
    law: computed_torque
    kp: [200.0, 200.0, 200.0]
    kv: [20.0, 20.0, 20.0]
    sign_mode: intent
    compensate: true
    effort_limit: [0.0, 0.0, 0.0]
    v_eps: [0.001, 0.001, 0.001]
    model_source: mujoco
    model_file: models/arm3.xml
