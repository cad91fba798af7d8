# Settings for realtime runs and for hardware, layered over a scenario:
#   launcher --scenario fig3e --mode realtime --params config/realtime.yaml
#   launcher --scenario fig6 --mode realtime --compose --params config/realtime.yaml
# (the periodic laws learn in realtime composed: --compose halves the command's latency;
# on a loaded machine add --rt-priority 20; see bench/README.md).
# The watchdog and ramp values are the defaults, written out as the one place to tune a
# real set-up (see the README, "Safety"); on a real-time system the watchdogs can be a few
# periods.  The two memory settings are not the defaults: a realtime loop applies each
# command a cycle or two late, and the exact periodic laws (EQUATIONS.md section 4) replay
# what that delay writes into their memory every period (see the README, "Realtime").
/**/estimator:
  ros__parameters:
    memory_filter: true           # periodic law: [1/4 1/2 1/4] on the recalled memory
    memory_projection: true       # periodic laws: memory kept in [0, khat_max]
    stuck_learning: raise_only    # sticking proves only kc >= |held effort|
    state_timeout: 0.05           # a longer gap between states is not integrated, s
    pinned_timeout: 1.0           # khat at khat_max longer than this is an ERROR, s
/**/controller:
  ros__parameters:
    state_timeout: 0.05           # zero effort while an input is older than this, s
    compensation_ramp: 0.05       # enable_compensation blends the feed-forward over this, s
/**/plant:
  ros__parameters:
    command_timeout: 0.05         # zero effort while the command is older than this, s
