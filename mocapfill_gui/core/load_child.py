"""Child process of the guarded reader: caps its own memory, parses, hands the take back."""

from __future__ import annotations

import pickle
import resource
import sys
from pathlib import Path

from mocapfill_gui.core.errors import TakeError
from mocapfill_gui.core.take import parse_take


def main(argv: list[str]) -> int:
    src, dst, limit = Path(argv[0]), Path(argv[1]), int(argv[2])
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    try:
        take = parse_take(src)
    except TakeError as e:
        print(f"TakeError: {e.problem}", file=sys.stderr)
        return 1
    tmp = dst.with_suffix(".part")
    with open(tmp, "wb") as f:
        pickle.dump(take, f, protocol=pickle.HIGHEST_PROTOCOL)
    tmp.rename(dst)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
