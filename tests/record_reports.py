"""The fill report and the batch report recorded: what a refactor of the outcomes must not change.

``mocapfill fill --report`` and one take of ``mocapfill batch`` (its job and its report, in
this process) on 85_02.c3d with gaps cut into it, auto choosing, with ``--max-quality`` so
some fills are left out with a reason. Paths are written relative to the run's folder and
the shared data; the seconds a take took are left out. ``tests/recorded_reports.json`` holds
them as recorded from the code before a refactor; ``test_recorded_reports.py`` compares,
key for key and value for value.

A deliberate change of a report re-records it (and says so in its commit)::

    .venv/bin/python -m tests.record_reports            # rewrite tests/recorded_reports.json
    .venv/bin/python -m tests.record_reports --check    # compare only, print what differs
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
DATA = REPO.parent / "shared" / "data"
RECORDED = REPO / "tests" / "recorded_reports.json"
TAKE = DATA / "takes" / "85_02.c3d"
# (label, start, stop), 0-based frames, stop exclusive: a lone marker, the take's start, a short one, a foot
CUTS = (("LWRA", 100, 160), ("LFHD", 300, 420), ("RKNE", 0, 40), ("RTOE", 500, 512), ("LTOE", 600, 720))
MAX_QUALITY = "8"  # mm: some of auto's fills are estimated worse and stay missing


def available() -> str | None:
    return None if TAKE.is_file() else f"real data not found: {TAKE}"


def _cut(folder: Path) -> Path:
    sys.path.insert(0, str(REPO / "tests"))
    from helpers import write_with_gaps
    from mocapfill_gui.core.take import load_take

    take = load_take(TAKE)
    return write_with_gaps(take, [(take.canonical.index(m), a, b) for m, a, b in CUTS], folder / "85_02_cut.c3d")


def _relative(doc: Any, folder: Path) -> Any:
    """``doc`` with the run's folder and the shared data named ``<run>`` and ``<data>``."""
    if isinstance(doc, dict):
        return {k: _relative(v, folder) for k, v in doc.items()}
    if isinstance(doc, list):
        return [_relative(v, folder) for v in doc]
    if isinstance(doc, str):
        return doc.replace(str(folder), "<run>").replace(str(DATA), "<data>")
    return doc


def fill_report(folder: Path) -> dict:
    """``mocapfill fill TAKE -o OUT --max-quality 8 --report REPORT``, in this process."""
    from mocapfill_gui.cli.main import main

    src = _cut(folder)
    report = folder / "report.json"
    code = main(["fill", str(src), "-o", str(folder / "clean.c3d"), "--max-quality", MAX_QUALITY,
                 "--report", str(report), "-q"])  # fmt: skip
    if code != 0:
        raise RuntimeError(f"mocapfill fill exited with {code}")
    return _relative(json.loads(report.read_text()), folder)


def batch_report(folder: Path) -> dict:
    """The batch's report of one take as ``mocapfill batch SRC -o OUT --max-quality 8`` writes it,
    its job run in this process (the cluster only distributes jobs)."""
    from mocapfill_gui.cli import batch_report as report
    from mocapfill_gui.cli.batch_job import BatchSettings, run_take

    src = _cut(folder)
    out = folder / "out"
    settings = BatchSettings(max_quality_mm=float(MAX_QUALITY))
    result = run_take(str(src), str(out / src.name), src.name, str(out), settings)
    result.seconds = 0.0  # a timing, not content
    return _relative(report.document([result], 1, False, settings.described()), folder)


def record() -> dict[str, dict]:
    out = {}
    for name, make in (("fill", fill_report), ("batch", batch_report)):
        with tempfile.TemporaryDirectory() as tmp:
            out[name] = make(Path(tmp))
    return out


def differences(want: Any, got: Any, where: str = "") -> list[str]:
    """Each key or value that differs, in words (empty when identical)."""
    if isinstance(want, dict) and isinstance(got, dict):
        lines = [f"{where}/{k}: missing" for k in want if k not in got]
        lines += [f"{where}/{k}: new" for k in got if k not in want]
        for k in want.keys() & got.keys():
            lines += differences(want[k], got[k], f"{where}/{k}")
        return lines
    if isinstance(want, list) and isinstance(got, list) and len(want) == len(got):
        return [line for i, (a, b) in enumerate(zip(want, got)) for line in differences(a, b, f"{where}[{i}]")]
    return [] if want == got and type(want) is type(got) else [f"{where}: {want!r} -> {got!r}"]


def load_recorded() -> dict[str, dict]:
    return json.loads(RECORDED.read_text())


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m tests.record_reports", description=__doc__.split("\n\n")[0])
    p.add_argument("--check", action="store_true", help="compare with the recording instead of rewriting it")
    args = p.parse_args(argv)
    why = available()
    if why:
        print(why, file=sys.stderr)
        return 1
    got = record()
    if args.check:
        diff = differences(load_recorded(), got)
        print("\n".join(diff) or "identical to the recording")
        return 1 if diff else 0
    RECORDED.write_text(json.dumps(got, indent=1) + "\n")
    print(f"recorded the fill and batch reports in {RECORDED.relative_to(REPO)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
