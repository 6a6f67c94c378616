"""Built-in demonstration data, made by the project's own code (no Qt)."""

from mocapfill_gui.demo.files import DemoFiles, demo_cache_dir, make_demo

__all__ = ["DemoFiles", "demo_cache_dir", "make_demo"]
