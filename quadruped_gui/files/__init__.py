"""The files the program reads and writes: scenarios (``scenario``), results (``results``), the
solver settings' table (``solver_settings``) and atomic writes (``atomic``)."""
