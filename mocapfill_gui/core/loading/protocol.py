"""What the guarded reader's parent (``guard``, ``batch``) and its child (``child``) agree on.

The child is started by name and answers through files in a work folder (a windowed
application on Windows may have no usable stderr), so both sides need the same flag, module
path, file names and exit codes; they live here, and neither side imports the other.
"""

from __future__ import annotations

CHILD_FLAG = "--mocapfill-load-child"  # a frozen bundle's executable, given this first, is the child
CHILD_MODULE = "mocapfill_gui.core.loading.child"  # ``python -m`` this, where there is an interpreter
MANY = "--many"  # the child's first argument when it reads a list of files (``batch``)
TMP_PREFIX = "mocapfill-load-"  # work folders, in the system's temporary folder
RESULT, ERROR, OWNER, STDERR = "take.pickle", "error.json", "owner.json", "stderr.txt"
LIST = "files.json"  # the files a ``MANY`` child reads, in order
MEMORY_EXIT = 3  # the child's exit code after a file it could not read for lack of memory


def result_name(i: int) -> str:
    """The ``i``-th file's parsed take, in a ``MANY`` child's folder."""
    return f"{i}.{RESULT}"


def error_name(i: int) -> str:
    """The ``i``-th file's error report, in a ``MANY`` child's folder."""
    return f"{i}.{ERROR}"
