"""Text from a file (marker labels, subject names, parameter strings) reaches the terminal as text.

A label can hold terminal control sequences (``\\x1b[2J`` clears the screen; others retitle the
window or worse). Every line the CLI prints goes through a stream that shows control characters
as visible escapes, leaving only newline, tab and the carriage return of progress lines.
"""

from __future__ import annotations

import re
import sys
from typing import TextIO

_CONTROL = re.compile(r"[\x00-\x08\x0b\x0c\x0e-\x1f\x7f-\x9f]")


def visible(text: str) -> str:
    return _CONTROL.sub(lambda m: f"\\x{ord(m.group()):02x}", text)


class SafeStream:
    """Wraps a text stream; everything else (isatty, fileno, flush, encoding) passes through."""

    def __init__(self, stream: TextIO):
        self._stream = stream

    def write(self, text: str) -> int:
        self._stream.write(visible(text))
        return len(text)

    def __getattr__(self, name: str):
        return getattr(self._stream, name)


def install() -> None:
    """Make ``sys.stdout`` and ``sys.stderr`` safe for the rest of the program (idempotent)."""
    for name in ("stdout", "stderr"):
        stream = getattr(sys, name)
        if stream is not None and not isinstance(stream, SafeStream):
            setattr(sys, name, SafeStream(stream))
