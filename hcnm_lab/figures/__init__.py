"""Where a run is drawn: matplotlib in, nothing of the store or the simulation.

- ``run``: a run's figures the way the paper draws them (its rounds over the scene, its
  behaviour-path probabilities by round), drawn round by round as the run goes
- ``animation``: one logged round as a GIF
- ``writer``: the figures as a companion of the MLflow writer, handed a live run's rounds

These take plain data (a scene layout, trajectory tables, probabilities) and import only
``hcnm_lab.core``; reading it from a store is the caller's part (``python -m
hcnm_lab.draw`` and ``python -m hcnm_lab.render`` read through ``hcnm_lab.report.runs``,
the tracking's helper hands over what the run sends it). The report's charts, which are
drawn from the report's own tables, are ``hcnm_lab.report.plots``.

Nothing is imported or re-exported here: import each module by its own name.
"""
