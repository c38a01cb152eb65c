"""Pictures of traces: the thesis-style plots (:mod:`gaitsynth.viz.plots`) and 3-D
replays (:mod:`gaitsynth.viz.render`). Reads traces; never runs a robot."""
