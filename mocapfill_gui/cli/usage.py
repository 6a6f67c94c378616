"""The command line's own mistakes: exit 2 with a message saying what to give, as argparse does.

Apart from ``common`` so that ``cli/main.py`` can catch it without importing the take reader.
"""

from __future__ import annotations


class UsageError(Exception):
    """The command line asks for something that cannot be: exit 2, the message says what to give."""
