"""When each foot is on the ground: timing, presets and the gait grid (``gait``), swing phases
and arcs (``swing``), the reach of the start and goal poses (``reach``)."""
