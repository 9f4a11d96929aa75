"""What a plan becomes outside the window: CSV (``export``), the timeline figure
(``timeline``), the replay as a GIF (``animate``), the solve report (``report``)."""
