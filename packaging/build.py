"""Build the standalone application into packaging/dist/mocapfill/ (any OS; see README.md).

    python packaging/build.py          # needs: pip install -e ".[bundle]"

Prints the build time and the bundle's size, and writes them to dist/build-info.json.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
NAME = "mocapfill"


def executable(dist: Path) -> Path:
    suffix = ".exe" if sys.platform == "win32" else ""
    return dist / NAME / f"mocapfill-gui{suffix}"


def folder_bytes(folder: Path) -> int:
    return sum(f.stat().st_size for f in folder.rglob("*") if f.is_file() and not f.is_symlink())


def build(dist: Path = HERE / "dist", work: Path = HERE / "build") -> dict:
    t0 = time.perf_counter()
    cmd = [sys.executable, "-m", "PyInstaller", "--noconfirm", "--clean", "--log-level", "WARN"]
    cmd += ["--distpath", str(dist), "--workpath", str(work), str(HERE / "mocapfill.spec")]
    subprocess.run(cmd, check=True)
    info = {
        "bundle": str(dist / NAME),
        "executable": str(executable(dist)),
        "build_s": round(time.perf_counter() - t0, 1),
        "size_mb": round(folder_bytes(dist / NAME) / 2**20, 1),
        "platform": sys.platform,
    }
    (dist / "build-info.json").write_text(json.dumps(info, indent=1) + "\n")
    return info


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--dist", type=Path, default=HERE / "dist", help="output folder (default: packaging/dist)")
    p.add_argument("--work", type=Path, default=HERE / "build", help="PyInstaller's work folder")
    a = p.parse_args(argv)
    info = build(a.dist, a.work)
    print(f"built {info['bundle']} in {info['build_s']:.0f} s: {info['size_mb']:.0f} MB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
