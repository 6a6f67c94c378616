"""``mocapfill``: gap report, check, batch fill and prior database commands.

Exit codes: 0 success, 1 an error (message on stderr naming the file), 2 a usage error.

A command's module, and with it numpy, the take reader and the fill methods, is imported only
once the command line names that command (``Commands``): ``mocapfill --help``, ``--version``
and a mistyped command start in a fraction of a second (benchmarks/startup.py).
"""

from __future__ import annotations

import argparse
import importlib
import logging
import sys
from collections.abc import Sequence
from typing import Any

from mocapfill_gui import __version__, process_modes
from mocapfill_gui.cli import safe_output
from mocapfill_gui.cli.usage import UsageError
from mocapfill_gui.core import logs
from mocapfill_gui.core.errors import MocapfillError

log = logging.getLogger(__name__)

# name: (module in mocapfill_gui.cli with ``configure(parser)``, its line in ``mocapfill --help``)
COMMANDS = {
    "gaps": ("gaps_cmd", "list the gaps of a take"),
    "check": ("check_cmd", "find label swaps, spikes and unlabelled fragments (faults beyond gaps)"),
    "fill": ("fill_cmd", "fill every gap a method can fill and write a cleaned C3D"),
    "export": ("export_cmd", "write the reviewed take (accepted fills) as TRC, CSV or C3D"),
    "evaluate": ("evaluate_cmd", "measure each method's error on gaps cut into a take"),
    "prior": ("prior_cmd", "build, grow or inspect a prior database of earlier takes"),
    "batch": ("batch_cmd", "fill every take of an archive on Dask (local workers or a cluster); resumable"),
    "calibrate": ("calibrate_cmd", "learn the error ranges' calibration table from a lab's own clean takes"),
}


def configure(name: str, parser: argparse.ArgumentParser) -> None:
    """Give command ``name``'s parser its description and options (once), importing its module."""
    if parser.get_default("run") is None:
        importlib.import_module(f"mocapfill_gui.cli.{COMMANDS[name][0]}").configure(parser)


class Commands(argparse._SubParsersAction):
    """The subcommands, listed by name and help alone; the one the command line names gets its
    options when argparse reaches it, so parsing, help and errors are exactly as if all had them."""

    def __call__(
        self, parser: argparse.ArgumentParser, namespace: argparse.Namespace, values: Any, option_string: Any = None
    ) -> None:
        name = values[0] if isinstance(values, Sequence) and values else None
        if name in COMMANDS:
            configure(name, self._name_parser_map[name])
        super().__call__(parser, namespace, values, option_string)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="mocapfill",
        description="Fill gaps in optical motion-capture takes (C3D) and report them.",
    )
    p.register("action", "parsers", Commands)
    p.add_argument("--version", action="version", version=f"mocapfill {__version__}")
    p.add_argument("-v", "--verbose", action="store_true", help="print debug messages on stderr (and log them)")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name, (_module, words) in COMMANDS.items():
        sub.add_parser(name, help=words)
    return p


def main(argv: list[str] | None = None) -> int:
    role = process_modes.run_if_asked(sys.argv[1:] if argv is None else argv)  # a bundle's reader or helper
    if role is not None:
        return role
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
