"""Errors a technician sees: each names the file and the problem in plain words."""
from __future__ import annotations

from pathlib import Path


class TakeError(Exception):
    """A file could not be read or written as a C3D take."""

    def __init__(self, path: str | Path, problem: str):
        self.path = str(path)
        self.problem = problem
        super().__init__(f"{self.path}: {problem}")
