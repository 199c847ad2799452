"""Every drawing of the lab: matplotlib in, nothing of the store or the simulation.

- ``run``: a run's figures the way the paper draws them (its rounds over the scene, its
  behaviour-path probabilities by round), drawn round by round as the run goes
- ``animation``: one logged round as a GIF
- ``writer``: the figures as a companion of the MLflow writer, handed a live run's rounds
- ``charts``: the report's charts (convergence time, success rate, converged rounds,
  profiles, sample-efficiency curves), drawn from the numbers the report computes

These take plain data (a scene layout, trajectory tables, probabilities) and import only
``hcnm_lab.core``; reading it from a store is the caller's part (``python -m
hcnm_lab.draw`` and ``python -m hcnm_lab.render`` read through ``hcnm_lab.report.runs``,
the tracking's helper hands over what the run sends it; ``hcnm_lab.report.plots`` says
what each of the report's charts shows, from its tables).

Nothing is imported or re-exported here: import each module by its own name.
"""
