"""Many solves: the study format (``study``), the runner on local processes or Dask (``batch``),
the sweep command (``sweep``) and the gait search (``gait_search``)."""
