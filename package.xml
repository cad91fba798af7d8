<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>adaptive_friction_ros</name>
  <version>0.1.0</version>
  <description>
    Adaptive Coulomb-friction compensation for ROS 2 after a Lyapunov-based estimator:
    estimator, controller, reference and simulated-plant nodes, rosbag recording and offline
    analysis, and reproduction of the paper's scenarios.
  </description>
  <maintainer email="maintainer@example.com">adaptive_friction_ros maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <!--
    The recorder and `analyze` also need the pip-only packages `rosbags`, `mcap` and
    `mcap-ros2-support` (no rosdep keys): `python3 -m pip install rosbags mcap mcap-ros2-support`
    (see docs/INSTALL.md).  `make` installs them into .venv.
    The MuJoCo plant backend (backend: mujoco, model_source: mujoco) needs the pip package
    `mujoco` (no rosdep key verified): `python3 -m pip install mujoco`; without it the
    package runs with the native plant.
    numba (optional, `python3 -m pip install numba` or Ubuntu's python3-numba) compiles the
    batch engine's arm plant step; without it the numpy step runs, with the same results.
  -->

  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>python3-pytest-rerunfailures</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
