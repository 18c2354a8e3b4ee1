"""The experiment tools, built on the runtime and the robot side, which know nothing of them:
``demo`` (``dsh demo``'s run), ``sweep`` (many seeded navigation runs, judged by the true
pose), ``runners`` (where a sweep's runs are done: processes or Ray tasks), ``study`` (grids
of held parameters), ``tuning`` (Ray Tune over them), ``plot`` (their figures), ``reads``
(which held parameters a run's schemas read), ``obstacles`` (the unmapped obstacles a run
meets: crates on the route, a passer-by), ``odometer`` (a run's path length and contacts)
and ``ballroom`` (the followball scene). Each is imported by its name."""
