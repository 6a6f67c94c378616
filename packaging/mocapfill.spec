# PyInstaller recipe of the standalone application: one folder with Python, Qt, numpy/scipy,
# the icon, the desktop entry and the C3D MIME type. Build it with packaging/build.py (any OS).
# ruff: noqa
import sys
from pathlib import Path

from PyInstaller.utils.hooks import collect_data_files, collect_dynamic_libs, collect_submodules

HERE = Path(SPECPATH)
NAME = "mocapfill"
ICONS = {"win32": HERE / "mocapfill.ico", "darwin": HERE / "mocapfill.icns"}  # optional, see README
icon = ICONS.get(sys.platform)

a = Analysis(
    [str(HERE / "entry.py")],
    pathex=[str(HERE.parent)],
    binaries=collect_dynamic_libs("ezc3d"),
    # the repository's resources/ (icon, desktop entry, C3D MIME type) go where the wheel puts them
    datas=collect_data_files("mocapfill_gui")
    + [(str(p), "mocapfill_gui/resources") for p in sorted((HERE.parent / "resources").iterdir()) if p.is_file()]
    + collect_data_files("ezc3d"),
    # every module of the application: the loader and helper modes, the method registry and the
    # package faces (mocapfill_gui/lazy_exports.py) import theirs by name, when first used
    hiddenimports=collect_submodules("mocapfill_gui"),
    excludes=[
        "tkinter",
        "pyqtgraph.examples",
        "pyqtgraph.jupyter",
        "IPython",
        "matplotlib",
        "PyQt5",
        "PyQt6",
        "PySide2",
        "pytest",
        "mypy",
        "PyInstaller",
    ],
    noarchive=False,
)
pyz = PYZ(a.pure)
exe = EXE(
    pyz,
    a.scripts,
    [],
    exclude_binaries=True,
    name="mocapfill-gui",
    console=False,  # a windowed application on Windows and macOS
    icon=str(icon) if icon and icon.exists() else None,
    upx=False,
)
coll = COLLECT(exe, a.binaries, a.datas, name=NAME, upx=False)
if sys.platform == "darwin":
    app = BUNDLE(
        coll,
        name="mocapfill.app",
        icon=str(icon) if icon and icon.exists() else None,
        bundle_identifier="org.mocapfill.gui",
        info_plist={
            "CFBundleDocumentTypes": [
                {"CFBundleTypeName": "C3D motion-capture data", "CFBundleTypeExtensions": ["c3d"], "CFBundleTypeRole": "Editor"}
            ],
            "NSHighResolutionCapable": True,
        },
    )
