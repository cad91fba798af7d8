"""
The ``launcher``: runs a scenario as a ROS graph of installed nodes (it is not a node).

:mod:`.cli` (the command line), :mod:`.launcher` (:class:`~.launcher.Launcher`: one run,
start to metrics), :mod:`.children` (the node processes), :mod:`.runfile` (the run's params
file and the lock that keeps two runs out of one graph), :mod:`.monitor` (the in-process
observer: graph readiness, intruders), :mod:`.observed` (the run's messages, its trace
and timing), :mod:`.container` (the ``container`` executable: the nodes in one process)
and :mod:`.stream_tap` (composed lockstep: the run's messages read in the container).
"""
