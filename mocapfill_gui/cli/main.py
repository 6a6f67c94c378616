"""``mocapfill``: gap report, batch fill and prior database commands.

Exit codes: 0 success, 1 an error (message on stderr naming the file), 2 a usage error.
"""

from __future__ import annotations

import argparse
import logging
import sys

from mocapfill_gui import __version__
from mocapfill_gui.cli import (
    batch_cmd,
    calibrate_cmd,
    evaluate_cmd,
    export_cmd,
    fill_cmd,
    gaps_cmd,
    prior_cmd,
    safe_output,
)
from mocapfill_gui.cli.common import UsageError
from mocapfill_gui.core import logs
from mocapfill_gui.core.errors import MocapfillError

log = logging.getLogger(__name__)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="mocapfill",
        description="Fill gaps in optical motion-capture takes (C3D) and report them.",
    )
    p.add_argument("--version", action="version", version=f"mocapfill {__version__}")
    p.add_argument("-v", "--verbose", action="store_true", help="print debug messages on stderr (and log them)")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    gaps_cmd.add_parser(sub)
    fill_cmd.add_parser(sub)
    export_cmd.add_parser(sub)
    evaluate_cmd.add_parser(sub)
    prior_cmd.add_parser(sub)
    batch_cmd.add_parser(sub)
    calibrate_cmd.add_parser(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    from mocapfill_gui.core.loading.guard import run_child_if_asked

    child = run_child_if_asked(sys.argv[1:] if argv is None else argv)  # a frozen bundle's loader mode
    if child is not None:
        return child
    from mocapfill_gui.engine.auto.helper_process import run_if_asked

    helper = run_if_asked(sys.argv[1:] if argv is None else argv)  # the bundle as auto's second process
    if helper is not None:
        return helper
    safe_output.install()  # labels from files may hold terminal control sequences
    args = build_parser().parse_args(argv)
    logs.setup("mocapfill", verbose=args.verbose)
    log.info("mocapfill %s: %s", __version__, " ".join(sys.argv[1:] if argv is None else argv))
    try:
        return int(args.run(args) or 0)
    except UsageError as e:  # as argparse reports a bad option: exit 2
        print(f"mocapfill {args.command}: error: {e}", file=sys.stderr)
        return 2
    except MocapfillError as e:  # names the file and the problem
        log.error("%s", e)
        print(f"mocapfill: error: {e}", file=sys.stderr)
        return 1
    except BrokenPipeError:  # output piped into `head` and the like
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except KeyboardInterrupt:
        print("mocapfill: interrupted; no output was written", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
