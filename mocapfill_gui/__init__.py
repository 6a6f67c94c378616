"""mocapfill: fill long gaps in optical motion-capture takes and review every fill."""

__version__ = "0.1.0"
