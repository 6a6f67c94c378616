"""Console commands (``mocapfill``) on the same engine the GUI uses."""
