"""The independent verifier of a result file (``check``): numpy only, nothing else of ours."""
