"""``mocapfill prior build|add|info|verify``: make, grow, inspect and check a prior database.

``cli/main.py`` calls ``configure(parser)`` when the command line names ``prior``, then ``run(args)``.
"""

from __future__ import annotations

import argparse
import sys
import time

from mocapfill_gui.engine.prior import (
    PriorError,
    add_to_database,
    build_database,
    check_new_database,
    load_database,
    save_database,
    verify_database,
)


def configure(p: argparse.ArgumentParser) -> None:
    """``mocapfill prior``'s description, options and what runs it (cli/main.py names the command)."""
    p.description = "Prior databases hold root-normalised poses of earlier takes for the prior fill."
    sub = p.add_subparsers(dest="prior_command", required=True)
    b = sub.add_parser("build", help="build a new database from C3D files and folders")
    b.add_argument("sources", nargs="+", help="C3D files or folders (searched recursively)")
    b.add_argument("-o", "--output", required=True, help="database folder to create")
    a = sub.add_parser("add", help="append takes to an existing database (nothing is rebuilt)")
    a.add_argument("database", help="database folder")
    a.add_argument("sources", nargs="+", help="C3D files or folders")
    for cmd in (b, a):  # many source takes: normalise them in parallel on the batch's Dask cluster
        where = cmd.add_mutually_exclusive_group()
        where.add_argument("--workers", type=int, metavar="N", help="normalise the takes on N local worker processes")
        where.add_argument("--scheduler", metavar="ADDRESS", help="... or on a running Dask scheduler")
    i = sub.add_parser("info", help="list a database's sources and size")
    i.add_argument("database", help="database folder")
    v = sub.add_parser("verify", help="check every array of a database against its recorded checksum")
    v.add_argument("database", help="database folder")
    p.set_defaults(run=run)


def _report(fraction: float, message: str) -> None:
    print(f"  {message}", file=sys.stderr)


def _print_skipped(skipped: list[str]) -> None:
    for s in skipped:
        print(f"skipped {s}", file=sys.stderr)


def run(args: argparse.Namespace) -> int:
    """0 on success; 1 with a message on stderr that names the file and the problem."""
    workers, scheduler = getattr(args, "workers", None), getattr(args, "scheduler", None)
    if workers is not None and workers < 1:
        print("mocapfill prior: error: --workers must be at least 1", file=sys.stderr)
        return 2
    if workers or scheduler:
        from mocapfill_gui.cli.batch_run import Cluster
        from mocapfill_gui.cli.cluster_map import cluster_mapper

        if args.prior_command == "build":
            try:
                check_new_database(args.output)  # before a cluster is started, or found missing
            except PriorError as e:
                print(f"mocapfill prior: {e}", file=sys.stderr)
                return 1
        cluster = Cluster(workers, scheduler)  # a bad address: a usage error or an error naming it, at once
        print(f"normalising on {scheduler or f'{cluster.n_workers} local workers'}", file=sys.stderr)
        try:
            return _run(args, cluster_mapper(cluster))
        finally:
            cluster.close()
    return _run(args, None)


def _run(args: argparse.Namespace, mapper) -> int:
    try:
        if args.prior_command == "build":
            t0 = time.perf_counter()
            check_new_database(args.output)  # before minutes of reading takes
            db = build_database(args.sources, progress=_report, mapper=mapper)
            save_database(db, args.output)
            _print_skipped(db.skipped)
            print(
                f"built {db.path}: {db.n_frames} frames from {len(db.chunks)} takes, "
                f"{len(db.labels)} markers, root {'+'.join(db.cluster)} ({time.perf_counter() - t0:.1f} s)"
            )
        elif args.prior_command == "add":
            before = set(load_database(args.database).skipped)
            db, new = add_to_database(args.database, args.sources, progress=_report, mapper=mapper)
            skipped = [s for s in db.skipped if s not in before]
            _print_skipped(skipped)
            unfit = [s for s in skipped if not s.endswith("already in the database")]
            if not new and unfit:
                print(f"mocapfill prior: {db.path}: none of the takes given fit the database "
                      f"({len(unfit)} skipped, listed above); nothing was added", file=sys.stderr)  # fmt: skip
                return 1
            print(
                f"added {len(new)} takes ({sum(c.n_frames for c in new)} frames) to {db.path}; now {db.n_frames} frames"
            )
        elif args.prior_command == "info":
            info = load_database(args.database).info()
            print(
                f"{info['path']}\n  {info['frames']} frames, {info['markers']} markers, units {info['units']}, "
                f"root {'+'.join(info['cluster'])}"
            )
            for s in info["sources"]:
                print(f"  {s['frames']:8d} frames  {s['rate']:g} Hz  {s['sha256'][:12]}  {s['source']}")
            for s in info["skipped"]:
                print(f"  skipped: {s}")
            print("  checked: manifest, and each array's shape, size and sampled checksum ('prior verify': all bytes)")
        elif args.prior_command == "verify":
            problems = verify_database(args.database)
            for s in problems:
                print(f"mocapfill prior: {s}", file=sys.stderr)
            if problems:
                return 1
            print(f"{args.database}: every array matches its checksum")
        else:  # argparse enforces the choice; kept for direct callers
            print(f"mocapfill prior: unknown command {args.prior_command!r}", file=sys.stderr)
            return 1
    except PriorError as e:
        print(f"mocapfill prior: {e}", file=sys.stderr)
        return 1
    return 0
