"""Autosave of a review session: a small JSON file plus one ``.npz`` per candidate fill.

The neighbour poses a prior fill rests on (k poses of the whole body per frame, megabytes) are
shared by the gaps solved together; they go into one ``poses-…npz`` per solve, which the
candidates name, so a both-arms fill stores them once instead of once per marker. Each gap
keeps the candidate a refill replaced (its "previous"), and the prior chosen for the take.

Layout: ``<take>.c3d.mocapfill/review-<sha16>.json`` next to the take, or, when the take's
folder is read-only, ``<data dir>/reviews/<name>-<hash of path and content>/``. The JSON is
the commit point: candidate files are written (atomically) before the JSON that names them,
the JSON is replaced atomically, and files no longer named are removed only afterwards, so a
process killed at any instant leaves either the previous or the new state, never a mix.
Accepting or rejecting rewrites only the JSON; values are written once per candidate.

One writer per take: a store holds the folder's lock (``review.lock``) from its creation until
``close``. A store that could not get it is read-only: it restores what the holder saved, says
who that is, and never writes or removes a file there (no save, no sweep of temporaries).
Temporaries are swept only by the holder, and only those of other, hence dead, writers.

Threads: fill workers ``prewrite`` while the GUI thread saves, and a save may come from any
thread. Every set the store keeps (files on disk, prewritten candidates, their pose blocks) is
read and changed under one lock, each check together with what it decides (a sweep's "unused"
and its removal, a block's "not on disk" and its claim), and saves and restores run one at a
time, so a sweep never removes a file a save or a worker has just come to need.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import threading
import time
import weakref
import zipfile
from pathlib import Path

import numpy as np

from mocapfill_gui.core.files import atomic_write, may_write, tag_of, writer_tag
from mocapfill_gui.core.gaps import Gap, missing_mask
from mocapfill_gui.core.paths import data_dir
from mocapfill_gui.core.regular_files import read_regular
from mocapfill_gui.engine.api import GapFill, NeighbourTrace
from mocapfill_gui.engine.check import Finding
from mocapfill_gui.review.candidates import (
    CANDIDATE_ID,
    evidence_arrays,
    evidence_record,
    read_candidate_arrays,
    read_evidence,
    read_pose_block,
    saved_range,
)
from mocapfill_gui.review.fill_record import fill_record, read_fill_meta, read_request
from mocapfill_gui.review.lock import Holder, ReviewLock
from mocapfill_gui.review.pose_files import SavedPoses, write_npz
from mocapfill_gui.review.provenance import Settings
from mocapfill_gui.review.session import ACCEPTED, DECISIONS, ReviewSession, new_candidate_id

log = logging.getLogger(__name__)
# 6: each candidate's error range (optional); 5: the check's findings and hand cuts with their
# decisions (a review without them has none, and is checked again); 4: typed fill records
# (fill_record.py); 3: fills' local-test evidence; 2: shared pose blocks, previous candidates,
# the prior (reads 1-5)
FORMAT_VERSION = 6
MAX_PRIOR_PATHS = 1000
REVIEW_BYTES = 256 * 2**20  # the JSON of 100,000 reviewed gaps is some 50 MB; more is not a review
__all__ = ["ReviewLocked", "ReviewStore", "atomic_write", "may_write", "open_session", "sidecar_folder"]


class ReviewLocked(PermissionError):
    """This instance opened the review read-only: another one writes it."""

    def __init__(self, folder: Path, holder: Holder):
        self.holder = holder
        super().__init__(f"{folder}: the review is read-only here; {holder.describe()} is reviewing this take")


def sidecar_folder(take_path: str | Path, sha256: str) -> Path:
    """Beside the take when its folder may be written, else in the user's data folder."""
    take_path = Path(take_path).absolute()
    beside = take_path.parent / f"{take_path.name}.mocapfill"
    if beside.is_dir():
        if may_write(beside):
            return beside
    elif not beside.exists() and may_write(take_path.parent):  # a plain file of that name: not ours to use
        return beside
    key = hashlib.sha256(f"{take_path}\n{sha256}".encode()).hexdigest()[:20]
    return data_dir() / "reviews" / f"{take_path.stem}-{key}"


def _jsonable(v):
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, (set, tuple)):
        return list(v)
    return str(v)


def review_name(sha256: str) -> str:
    """The autosave's JSON in its folder: one per version of the take."""
    return f"review-{sha256[:16]}.json"


class ReviewStore:
    """Saves and restores one session; install ``store.save`` as ``session.autosave``."""

    def __init__(self, folder: str | Path, sha256: str):
        self.folder = Path(folder)
        self.sha256 = sha256
        self.lock = ReviewLock.acquire(self.folder)
        self._release = weakref.finalize(self, self.lock.release)
        self.prefix = f"cand-{sha256[:16]}-"
        self.block_prefix = f"poses-{sha256[:16]}-"
        self._on_disk: set[str] = set()
        self._blocks_on_disk: set[str] = set()
        self._loaded_blocks: dict[str, SavedPoses | None] = {}  # while restoring: each block checked once
        self.problems: list[str] = []
        self._prewritten: set[str] = set()  # written by a worker, not yet named by the JSON
        self._prewritten_blocks: dict[str, str] = {}  # prewritten candidate id -> the pose block it names
        self._lock = threading.RLock()  # guards every set above and the two fields below
        self._saving = threading.RLock()  # one save or restore at a time, whichever thread asks
        self._swept = False  # the folder was listed once for leftovers of an earlier run
        self.saves = 0

    @classmethod
    def for_take(cls, take_path: str | Path, sha256: str) -> ReviewStore:
        return cls(sidecar_folder(take_path, sha256), sha256)

    @property
    def read_only(self) -> bool:
        return not self.lock.held

    @property
    def holder(self) -> Holder:
        """The writer of this review (this process unless ``read_only``)."""
        return self.lock.holder

    def close(self) -> None:
        """Give up the folder's lock (the store is not used afterwards)."""
        self._release()

    def _check_writer(self) -> None:
        if self.read_only:
            raise ReviewLocked(self.folder, self.holder)

    @property
    def json_path(self) -> Path:
        return self.folder / review_name(self.sha256)

    def _cand_path(self, cid: str) -> Path:
        if not CANDIDATE_ID.fullmatch(cid):  # ids come from the sidecar: never a path outside the folder
            raise ValueError(f"{self.json_path}: {cid[:40]!r} is not a candidate id")
        return self.folder / f"{self.prefix}{cid}.npz"

    def _block_path(self, key: str) -> Path:
        if not CANDIDATE_ID.fullmatch(key):
            raise ValueError(f"{self.json_path}: {key[:40]!r} is not a pose block key")
        return self.folder / f"{self.block_prefix}{key}.npz"

    # -- save --------------------------------------------------------------------------
    def save(self, session: ReviewSession) -> None:
        self._check_writer()
        with self._saving:
            self._save(session)

    def _save(self, session: ReviewSession) -> None:
        self.folder.mkdir(parents=True, exist_ok=True)
        gaps = {}
        wanted: set[str] = set()
        blocks: set[str] = set()
        for g, e in session.entries.items():
            if e.candidate is None and e.decision is None:
                continue
            rec: dict = {"decision": e.decision}
            if e.candidate is not None:
                rec.update(self._record(e.candidate_id, e.candidate, e.request, wanted, blocks))
                if e.previous is not None and e.previous_id:
                    rec["previous"] = self._record(e.previous_id, e.previous, e.previous_request, wanted, blocks)
            gaps[g.key] = rec
        doc = {
            "format": "mocapfill-review",
            "version": FORMAT_VERSION,
            "take": session.take_path,
            "sha256": session.sha256,
            "n_frames": session.n_frames,
            "labels": session.labels,
            "saved_at": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
            "prior": session.prior_choice,
            "findings": {
                "checked": session.findings.checked,
                "items": [
                    {"finding": e.finding.to_record(), "decision": e.decision}
                    for e in session.findings.entries.values()
                ],
            },
            "gaps": gaps,
        }
        atomic_write(
            self.json_path, json.dumps(doc, default=_jsonable, separators=(",", ":")).encode()
        )  # C encoder: no indent
        with self._lock:
            self.saves += 1
        self._sweep(wanted, blocks)

    def _record(self, cid: str, c: GapFill, request: Settings | None, wanted: set[str], blocks: set[str]) -> dict:
        """The JSON record of one candidate, its values on disk (written now if they are not yet)."""
        wanted.add(cid)
        with self._lock:
            known = cid in self._on_disk
        if not known and not self._cand_path(cid).exists():
            self._write_candidate(cid, c)
        with self._lock:
            self._on_disk.add(cid)
            self._prewritten.discard(cid)
            self._prewritten_blocks.pop(cid, None)
        nb = c.neighbours
        if nb is not None and nb.block_key is not None:
            blocks.add(nb.block_key)
        rec = {
            "candidate": cid,
            **fill_record(c, request),
            "donors": list(c.donors),
            "quality": c.quality,
            "quality_basis": c.quality_basis,
            "group": c.group,
        }
        if c.evidence is not None:  # its test fills are in the candidate's file
            rec["evidence"] = evidence_record(c.evidence, c.gap)
        if c.error_range is not None:
            rec["error_range"] = c.error_range.as_dict()
        return rec

    def _sweep(self, wanted: set[str], blocks: set[str]) -> None:
        """Remove candidates and pose blocks no longer named (nor prewritten for a running fill).

        The first save lists the folder (files left by a killed run); later saves remove only
        what they know went out of use, so a decision costs no folder listing. Each file is
        judged unused and removed under the lock: a worker reusing a pose block meanwhile
        finds it gone and writes it again, never names a block that is then removed."""
        with self._lock:
            if self._swept:
                known = [self._cand_path(cid) for cid in self._on_disk - wanted]
                known_blocks = [self._block_path(key) for key in self._blocks_on_disk - blocks]
            else:
                known = list(self.folder.glob(f"{self.prefix}*.npz"))
                known_blocks = list(self.folder.glob(f"{self.block_prefix}*.npz"))
                self._swept = True
            for p in known:
                cid = p.stem[len(self.prefix) :]
                if cid not in wanted and cid not in self._prewritten:
                    p.unlink(missing_ok=True)
                    self._on_disk.discard(cid)
            named = set(self._prewritten_blocks.values())
            for p in known_blocks:
                key = p.stem[len(self.block_prefix) :]
                if key not in blocks and key not in named:
                    p.unlink(missing_ok=True)
                    self._blocks_on_disk.discard(key)

    def prewrite(self, c: GapFill) -> str:
        """Write a candidate's values ahead of its command (from the fill worker's thread, so
        the GUI thread's autosave only rewrites the small JSON); returns its candidate id."""
        self._check_writer()
        cid = new_candidate_id()
        self.folder.mkdir(parents=True, exist_ok=True)
        with self._lock:  # before writing: a save on the GUI thread meanwhile must keep its pose block
            self._prewritten.add(cid)
            if c.neighbours is not None and c.neighbours.block_key is not None:
                self._prewritten_blocks[cid] = c.neighbours.block_key
        try:
            self._write_candidate(cid, c)
        except BaseException:
            with self._lock:
                self._prewritten.discard(cid)
                self._prewritten_blocks.pop(cid, None)
            raise
        return cid

    def _write_candidate(self, cid: str, c: GapFill) -> None:
        arrays: dict[str, np.ndarray] = {"values": np.asarray(c.values, dtype=np.float64)}
        if c.frame_cost is not None:
            arrays["frame_cost"] = np.asarray(c.frame_cost)
        if c.evidence is not None:
            arrays.update(evidence_arrays(c.evidence, c.gap))
        nb = c.neighbours
        if nb is not None:
            arrays.update(
                nb_start=np.asarray(nb.start, np.int64),
                nb_sources=np.array(nb.sources, dtype=str),
                nb_take_index=nb.take_index,
                nb_frame=nb.frame,
                nb_weight=nb.weight,
            )
            key = nb.block_key
            if key is not None:  # the poses once per solve, named by every candidate of it
                self._write_block(key, nb)
                arrays["nb_block"] = np.array(key)
        write_npz(self._cand_path(cid), arrays, compress=True)  # its (n, k) neighbour tables shrink 5x

    def _write_block(self, key: str, nb: NeighbourTrace) -> None:
        """The block of ``nb``'s solve, posed for the write if it was left for later (then dropped)."""
        with self._lock:
            if key in self._blocks_on_disk:
                return
        path = self._block_path(key)
        if not path.exists():
            block = nb.block if nb.block is not None else nb.posed().block
            assert block is not None  # a trace with a key has a block or makes one
            write_npz(path, {"start": np.asarray(block.start, np.int64), "poses": block.poses})
        with self._lock:
            self._blocks_on_disk.add(key)

    # -- load --------------------------------------------------------------------------
    def load_into(self, session: ReviewSession, sweep: bool = True) -> int:
        """Restore decisions and candidates; returns how many gaps got something back.

        Raises ``ValueError`` when the autosave exists but cannot be read, so the caller can
        tell the technician instead of silently starting over. A single unreadable candidate
        file only loses that gap (listed in ``self.problems``); a decision on a candidate
        whose values are lost is not restored, since it could not be exported.
        """
        with self._saving:
            return self._load_into(session, sweep)

    def _load_into(self, session: ReviewSession, sweep: bool) -> int:
        self.problems = []
        if sweep:  # a reader that only looks (``mocapfill export``) leaves a running writer's files alone
            self._remove_stale_temporaries()
        if not self.json_path.exists():
            return 0
        try:
            doc = json.loads(read_regular(self.json_path, REVIEW_BYTES).decode("utf-8"))
        except RecursionError:
            raise ValueError(f"{self.json_path}: the autosaved review is damaged (nested too deeply)") from None
        except (OSError, ValueError) as e:
            raise ValueError(f"{self.json_path}: the autosaved review cannot be read ({e})") from None
        if not isinstance(doc, dict) or not isinstance(doc.get("gaps", {}), dict):
            raise ValueError(f"{self.json_path}: the autosave is not a mocapfill review (a JSON {type(doc).__name__})")
        if doc.get("sha256") != session.sha256:
            raise ValueError(f"{self.json_path}: the autosave belongs to another version of the take")
        self._read_findings(doc.get("findings"), session)  # they decide which gaps there are
        restored = 0
        for key, rec in doc.get("gaps", {}).items():
            try:
                gap = Gap.from_key(key)
            except ValueError:
                self.problems.append(f"{self.json_path}: {str(key)[:40]!r} is not a gap; entry dropped")
                continue
            if gap not in session.entries:
                continue
            if not isinstance(rec, dict) or rec.get("decision") not in (None, *DECISIONS):
                self.problems.append(f"{self.json_path}: the entry of gap {gap.key} is damaged; dropped")
                continue
            cand, cid, request = None, rec.get("candidate") or "", None
            decision = rec.get("decision")
            if cid:
                try:
                    cand = self._read_candidate(str(cid), gap, rec, session)
                    request = read_request(rec, cand.ref)
                    self._known_on_disk(cid)
                except ValueError as e:
                    self.problems.append(str(e))
                    cid, decision = "", (decision if decision != ACCEPTED else None)
            prev, prev_id, prev_request = (
                self._read_previous(rec.get("previous"), gap, session) if cand is not None else (None, "", None)
            )
            session.restore(gap, cand, cid, decision, prev, prev_id, request, prev_request)
            restored += 1
        session.prior_choice = self._read_prior_choice(doc.get("prior"))
        self._loaded_blocks = {}
        return restored

    def _read_findings(self, rec, session: ReviewSession) -> None:
        """The findings and their decisions (none in a review saved before findings were kept); a
        damaged one is dropped and said, the others kept. The session's gaps follow the accepted ones."""
        if rec is None:
            return
        items = rec.get("items") if isinstance(rec, dict) else None
        if not isinstance(items, list):
            self.problems.append(f"{self.json_path}: the findings of this take are damaged; the check runs again")
            return
        got = []
        for item in items:
            try:
                if not isinstance(item, dict) or item.get("decision") not in (None, *DECISIONS):
                    raise ValueError("a finding's decision is damaged")
                f = Finding.from_record(item.get("finding"))
                f.edit.check(session.n_frames, len(session.labels))
            except ValueError as e:
                self.problems.append(f"{self.json_path}: a finding is damaged ({e}); dropped")
                continue
            got.append((f, item.get("decision")))
        session.findings.restore(got, bool(rec.get("checked")))
        session.regap()

    def _read_previous(self, rec, gap: Gap, session: ReviewSession) -> tuple[GapFill | None, str, Settings | None]:
        """The candidate a refill replaced; losing it loses only the comparison, so it is said and skipped."""
        if rec is None:
            return None, "", None
        cid = rec.get("candidate") if isinstance(rec, dict) else None
        if not isinstance(cid, str) or not cid:
            self.problems.append(f"{self.json_path}: the previous candidate of gap {gap.key} is damaged; dropped")
            return None, "", None
        try:
            prev = self._read_candidate(cid, gap, rec, session)
        except ValueError as e:
            self.problems.append(f"{e} (the previous candidate, kept to compare)")
            return None, "", None
        self._known_on_disk(cid)
        return prev, cid, read_request(rec, prev.ref)

    def _known_on_disk(self, cid: str) -> None:
        with self._lock:
            self._on_disk.add(cid)

    def _read_prior_choice(self, rec) -> dict | None:
        """The prior chosen for the take: a list of paths and a label map of string pairs, or nothing."""
        if rec is None:
            return None
        paths = rec.get("paths") if isinstance(rec, dict) else None
        pairs = rec.get("label_map", []) if isinstance(rec, dict) else None
        ok = (
            isinstance(paths, list)
            and len(paths) <= MAX_PRIOR_PATHS
            and all(isinstance(p, str) and 0 < len(p) <= 4096 for p in paths)
            and isinstance(pairs, list)
            and all(isinstance(q, list) and len(q) == 2 and all(isinstance(x, str) for x in q) for q in pairs)
        )
        if not ok or not isinstance(paths, list) or not isinstance(pairs, list):
            self.problems.append(f"{self.json_path}: the prior remembered with this take is damaged; not used")
            return None
        return {"paths": list(paths), "label_map": [list(q) for q in pairs]}

    def _remove_stale_temporaries(self) -> None:
        """Temp files of a write that was killed half-way; never named by the JSON, never read.

        Only the lock holder sweeps, so every other writer of these files is gone; this
        process's own temporaries (another store on the folder, a fill still writing) stay."""
        if self.read_only or not self.folder.is_dir():
            return
        mine = writer_tag()
        for p in self.folder.glob(".*.tmp*"):
            if tag_of(p.name) != mine:
                p.unlink(missing_ok=True)

    def _read_candidate(self, cid: str, gap: Gap, rec: dict, session: ReviewSession) -> GapFill:
        path = self._cand_path(cid)
        try:
            a = read_candidate_arrays(path, gap, len(session.labels))
        except (OSError, ValueError, zipfile.BadZipFile, EOFError) as e:
            raise ValueError(f"{path}: candidate values of gap {gap.key} cannot be restored ({e})") from None
        try:
            if not isinstance(rec.get("quality"), (int, float, type(None))):
                raise ValueError("its estimate is not a number")
            ref, params, auto, subject = read_fill_meta(rec)
        except ValueError as e:
            raise ValueError(f"{path}: the record of gap {gap.key} is damaged ({e})") from None
        nb = None
        if "nb_take_index" in a:
            start = int(a["nb_start"])
            saved = (
                self._pose_block(str(a["nb_block"]), start, a["nb_take_index"].shape, session)
                if "nb_block" in a
                else None
            )
            nb = NeighbourTrace(
                start,
                [str(s) for s in a["nb_sources"]],
                a["nb_take_index"],
                a["nb_frame"],
                a["nb_weight"],
                a.get("nb_poses"),  # a review saved before pose blocks holds them per candidate
                posing=saved,
            )
        try:
            evidence = read_evidence(rec.get("evidence"), a, session.n_frames)
        except ValueError as e:  # only shown, never exported: the fill stays, without it
            log.warning("%s: %s; the fill is restored without them", path, e)
            evidence = None
        return GapFill(
            gap,
            a["values"],
            ref,
            params,
            tuple(rec.get("donors") or ()),
            rec.get("quality"),
            rec.get("quality_basis", ""),
            a.get("frame_cost"),
            nb,
            rec.get("group", ""),
            evidence,
            auto,
            subject,
            saved_range(rec, path),
        )

    def _pose_block(self, key: str, start: int, shape: tuple[int, ...], session: ReviewSession) -> SavedPoses | None:
        """The pose block a candidate names, checked once per restore and read again when its gap
        is shown (never all held: 16 KB per filled frame). The poses only serve the 3-D view:
        when the block is lost or does not cover the candidate, the fill stays, without them."""
        if key not in self._loaded_blocks:
            path = self._block_path(key)
            try:
                b_start, poses = read_pose_block(path, session.n_frames, len(session.labels))
                self._loaded_blocks[key] = SavedPoses(
                    path, key, b_start, poses.shape, session.n_frames, len(session.labels)
                )
                with self._lock:
                    self._blocks_on_disk.add(key)
            except (OSError, ValueError, zipfile.BadZipFile, EOFError) as e:
                log.warning("%s: neighbour poses not restored (%s)", path, e)
                self._loaded_blocks[key] = None
        block = self._loaded_blocks[key]
        if block is None:
            return None
        n, k = shape
        if not (block.start <= start and start + n <= block.start + block.shape[0] and block.shape[1] == k):
            log.warning("%s: the pose block does not cover frames %d.. (k %d); poses not restored", key, start, k)
            return None
        return block


def new_session(take, sha256: str, gaps) -> ReviewSession:
    """An empty review of ``take``: markers named as the technician knows them (``Ben:LWRA``
    where actors share the take), frames numbered as the file numbers them."""
    return ReviewSession(
        str(take.path),
        sha256,
        gaps,
        take.display_labels,
        take.n_frames,
        take.rate,
        first_frame=take.first_frame,
        subjects=take.subject_of,
        missing=missing_mask(take.positions),
    )


def read_review(take) -> tuple[ReviewSession, Path | None]:
    """The review autosaved beside ``take``, read without changing anything on disk.

    Returns (session, the autosave's folder, or None when the take has no review yet). Raises
    ``ValueError`` naming the file when the autosave cannot be read.
    """
    from mocapfill_gui.core.gaps import find_gaps

    session = new_session(take, take.sha256, find_gaps(take.positions).gaps)
    folder = sidecar_folder(take.path, take.sha256)
    if not (folder / review_name(take.sha256)).exists():  # no store: it would make the folder
        return session, None
    store = ReviewStore(folder, take.sha256)
    try:
        store.load_into(session, sweep=False)
    finally:
        store.close()
    return session, store.folder


def open_session(take, sha256: str | None = None) -> tuple[ReviewSession, ReviewStore, int, str]:
    """Session for a loaded take, with its autosave restored and hooked up.

    Returns (session, store, gaps restored, problem). When the autosave is damaged the
    session starts fresh and ``problem`` says why, for the technician; the damaged JSON is
    kept beside as ``.damaged`` before the first new decision replaces it.
    """
    from mocapfill_gui.core.gaps import find_gaps
    from mocapfill_gui.core.take import file_sha256

    sha = sha256 or getattr(take, "sha256", "") or file_sha256(take.path)
    report = find_gaps(take.positions)
    session = new_session(take, sha, report.gaps)
    store = ReviewStore.for_take(take.path, sha)
    problem = ""
    try:
        restored = store.load_into(session)
    except ValueError as e:
        problem, restored = str(e), 0
        session = new_session(take, sha, report.gaps)
        if not store.read_only:  # the holder's file is the holder's to set aside
            try:
                os.replace(store.json_path, store.json_path.with_suffix(".json.damaged"))
            except OSError:
                pass
    if problem:
        log.warning("review of %s starts fresh: %s", take.path, problem)
    if store.problems:
        log.warning("review of %s: %d candidates not restored: %s", take.path, len(store.problems), store.problems[:5])
        what = "finding(s) or candidate fill(s)" if any("finding" in p for p in store.problems) else "candidate fill(s)"
        problem = f"{len(store.problems)} {what} could not be restored:\n" + "\n".join(store.problems[:5])
    session.autosave = store.save
    return session, store, restored, problem
