"""
Parameters of the running nodes, not of the laws: timing mode, start-up, watchdogs, recording.

:mod:`adaptive_friction_ros.core.params` appends these to the law and model tables of each
node (``SECTIONS``); the recorder has only these.  Times are in seconds; a timeout of 0
switches its watchdog off.
"""

from __future__ import annotations

from adaptive_friction_ros.core.paramspec import ParamSpec
from adaptive_friction_ros.core.topics import TOPIC_TYPES

__all__ = ['EXECUTORS', 'PLANT_NODE', 'REFERENCE_NODE', 'ESTIMATOR_NODE', 'CONTROLLER_NODE',
           'RECORDER']

_MODE = ParamSpec('mode', 'str', 'realtime',
                  'Timing mode: realtime (wall-clock cycles at rate_hz) or lockstep (one step '
                  "per command, sim time from the plant's /clock).",
                  choices=('realtime', 'lockstep'), read_only=True)

#: The executors a node (or the container) can spin on; the first is the default.  The
#: MultiThreadedExecutor is not among them: measured in this rclpy, a composed fig3a ran
#: at 32 Hz on it, and lockstep runs stalled at random steps (bench/README.md).
EXECUTORS = ('events', 'single')

_EXECUTOR = ParamSpec('executor', 'str', EXECUTORS[0],
                      "The process's executor: events (rclpy.experimental.EventsExecutor: "
                      'the lowest latency and CPU measured, bench/README.md) or single '
                      '(SingleThreadedExecutor). In a container every node must agree.',
                      choices=EXECUTORS, read_only=True)

PLANT_NODE: tuple[ParamSpec, ...] = (
    _MODE,
    _EXECUTOR,
    ParamSpec('autostart', 'bool', True,
              'Start without the plant/start service: at once (realtime), or once '
              '/joint_states, /effort_commands and /clock are matched (lockstep).',
              read_only=True),
    ParamSpec('max_steps', 'int', 0,
              'lockstep: end the run after this many steps (0 = run until stopped).',
              0, 2**62, read_only=True),
    ParamSpec('command_timeout', 'float', 0.05,
              'realtime watchdog: apply zero effort while the last command is older than '
              'this, s (a dead controller must not leave its last effort applied); 0 = off.',
              0.0, 10.0),
)

REFERENCE_NODE: tuple[ParamSpec, ...] = (_MODE, _EXECUTOR)

ESTIMATOR_NODE: tuple[ParamSpec, ...] = (
    _MODE,
    _EXECUTOR,
    ParamSpec('state_timeout', 'float', 0.05,
              'realtime: a gap between two states longer than this (a plant restart, a '
              'stall) is not integrated as one step: the next state starts the estimator '
              'again from the current estimate, s; 0 = integrate every gap.', 0.0, 100.0),
    ParamSpec('pinned_timeout', 'float', 1.0,
              'Report ERROR on /diagnostics when an estimate stays at khat_max longer than '
              'this, s (a wound-up or diverging estimate); 0 = never.', 0.0, 1e6),
    ParamSpec('reset_ramp', 'float', 0.05,
              'estimator/reset: move the published estimate to khat_initial over this time '
              '(and learn from there), so a reset is no effort step, s; 0 = at once.',
              0.0, 10.0),
)

CONTROLLER_NODE: tuple[ParamSpec, ...] = (
    _MODE,
    _EXECUTOR,
    ParamSpec('trigger', 'str', 'state',
              'realtime: when a command is computed. state = as soon as the estimate of a '
              "new joint state arrives (one command per state; the plant's period is the "
              'clock; a state whose estimate never came is commanded with the last estimate '
              'when the next state arrives), timer = on its own rate_hz cycle with the '
              'newest inputs (adds up to one period of phase delay).',
              choices=('state', 'timer'), read_only=True),
    ParamSpec('state_timeout', 'float', 0.05,
              'realtime watchdog: publish zero effort (and report STALE) while the joint '
              'state, the estimate or the reference is older than this, s; 0 = off.',
              0.0, 10.0),
    ParamSpec('compensation_ramp', 'float', 0.05,
              'Blend the friction feed-forward in (or out) over this time when compensation '
              'is switched on (off), so the switch is no effort step, s; 0 = at once.',
              0.0, 10.0),
)

RECORDER: tuple[ParamSpec, ...] = (
    ParamSpec('mode', 'str', 'auto',
              'Timing mode of the recorded run: auto = lockstep when use_sim_time is true, '
              'else realtime.', choices=('auto', 'realtime', 'lockstep'), read_only=True),
    ParamSpec('output', 'str', '',
              'Bag directory to create (must not exist, or be empty); empty = '
              'rosbag2_YYYY_MM_DD-HH_MM_SS in the working directory.', read_only=True),
    ParamSpec('topics', 'str[]', list(TOPIC_TYPES),
              "Topics to record; relative names resolve in the node's namespace.",
              read_only=True),
    ParamSpec('scenario', 'str', '',
              'Scenario name or YAML path, stored in the bag metadata (empty = none).',
              read_only=True),
    ParamSpec('metadata', 'str', '', 'JSON object of extra custom metadata for the bag.',
              read_only=True),
    ParamSpec('flush_interval', 'float', 1.0, 'Wall time between chunk flushes to disk, s.',
              0.0, 60.0, positive=True, read_only=True),
    _EXECUTOR,
)
