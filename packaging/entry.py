"""Entry script of the standalone application: the GUI, or (first argument
``--mocapfill-load-child``) the guarded take reader re-running this executable."""

import multiprocessing
import sys

from mocapfill_gui.__main__ import main

if __name__ == "__main__":
    multiprocessing.freeze_support()  # harmless unless a library starts worker processes
    sys.exit(main())
