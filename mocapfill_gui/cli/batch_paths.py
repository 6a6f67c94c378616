"""Where a batch writes, checked before its first take is read: the output folder and the report.

Paths are compared as the file system resolves them, so ``SRC/sub/../take.c3d`` or a link to a
source is the source. A clash between the command's own paths is a usage error (exit 2): the
report, or the CSV beside it, on a take the batch reads or writes, or named ``.c3d`` (a later
batch would read it as a take), or a report named ``.csv`` (its CSV would be the report itself).
A problem of the file system is an error naming the path (exit 1): an output folder under a
file, a report folder that is missing or cannot be written, a report that is a folder, a file
at the report's place that is no batch report, which is only replaced with ``--overwrite``.
"""

from __future__ import annotations

import os
from pathlib import Path

from mocapfill_gui.cli.batch_run import Job
from mocapfill_gui.cli.outputs import resolved
from mocapfill_gui.cli.usage import UsageError
from mocapfill_gui.core.errors import MocapfillError
from mocapfill_gui.core.export import check_folder
from mocapfill_gui.core.files import may_write
from mocapfill_gui.core.regular_files import open_regular

REPORT_NAME = "mocapfill-batch-report.json"
REPORT_START = b'{\n "format": "mocapfill-batch-report/'  # how batch_report.write begins every report
CSV_START = b"row,take,status,"


def check_output_folder(out_root: Path) -> None:
    """The output folder, or the folder it will be made in, is a folder this user may write."""
    folder = out_root
    while not folder.exists() and not folder.is_symlink() and folder != folder.parent:
        folder = folder.parent
    if not folder.is_dir():
        raise MocapfillError(out_root, f"{folder} is a file, not a folder; the batch writes into a folder")
    if not may_write(folder):
        raise MocapfillError(out_root, f"folder {folder} cannot be written (permission denied, or marked read-only)")


def report_paths(given: str | None, out_root: Path, jobs: list[Job], overwrite: bool) -> tuple[Path, Path]:
    """(REPORT.json, REPORT.csv), refused before the run when either may not be written."""
    report = Path(given).expanduser().absolute() if given else out_root / REPORT_NAME
    option = f"--report {given}" if given else "the report"
    if report.suffix.lower() == ".csv":
        raise UsageError(f"{option}: its CSV is written beside it with the same name ending .csv; "
                         "give the report a name ending .json")  # fmt: skip
    sheet = report.with_suffix(".csv")
    takes = {resolved(j.source): ("a source take", j.source) for j in jobs}
    takes.update({resolved(j.output): ("an output take", j.output) for j in jobs})
    for path in (report, sheet):
        clash = takes.get(resolved(path))
        if clash is not None:
            raise UsageError(f"{option}: {path} is {clash[0]} of this batch ({clash[1]}); a report never replaces a "
                             "take — give it another name")  # fmt: skip
        if path.suffix.lower() == ".c3d":
            raise UsageError(f"{option}: a report named .c3d would be read as a take by a later batch; "
                             "give a name ending .json")  # fmt: skip
    for path, start in ((report, REPORT_START), (sheet, CSV_START)):
        _check_report_file(path, start, out_root, overwrite)
    return report, sheet


def _check_report_file(path: Path, start: bytes, out_root: Path, overwrite: bool) -> None:
    if path.is_dir():
        raise MocapfillError(path, "is a folder; give the report file's name")
    inside_output = resolved(path.parent) == resolved(out_root) or resolved(out_root) in resolved(path.parent).parents
    if not (inside_output and not out_root.exists()):  # the batch makes its output folder itself
        check_folder(path.parent, path)
    if (path.exists() or path.is_symlink()) and not overwrite and not _is_ours(path, start):
        raise MocapfillError(path, "already exists and is not a report of mocapfill batch; refusing to replace it "
                                   "without --overwrite")  # fmt: skip


def _is_ours(path: Path, start: bytes) -> bool:
    """A report an earlier batch wrote (a rerun replaces its own report): it begins as they all do."""
    try:
        with os.fdopen(open_regular(path), "rb") as f:
            return f.read(len(start)) == start
    except OSError:  # a pipe, a device, unreadable: not ours
        return False
