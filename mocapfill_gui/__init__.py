"""mocapfill: fill long gaps in optical motion-capture takes and review every fill."""

import logging

__version__ = "0.2.0"  # the one place the version is written; pyproject.toml reads it

# a library stays quiet unless a front end (GUI, CLI) sets up logging (core/logs.py)
logging.getLogger(__name__).addHandler(logging.NullHandler())
