"""The robot's numbers beyond the dynamics in ``srbd``: the table of its fields (``fields``)."""
