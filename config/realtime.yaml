# Settings for realtime runs and hardware, layered over a scenario:
#   launcher --scenario fig3e --mode realtime --params config/realtime.yaml
# stuck_learning: raise_only keeps khat from dipping at every reversal when the command lags
# the state by a cycle (it does not change a lockstep run of the paper's single-mass
# scenarios: see the README, "Realtime and hardware").
estimator:
  ros__parameters:
    stuck_learning: raise_only
