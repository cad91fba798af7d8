# Settings for realtime runs and for hardware, layered over a scenario:
#   launcher --scenario fig3e --mode realtime --params config/realtime.yaml
# Every value here is the default, written out as the one place to tune a real set-up (see
# the README, "Safety"): on a real-time system the watchdogs can be a few periods.
/**/estimator:
  ros__parameters:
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
