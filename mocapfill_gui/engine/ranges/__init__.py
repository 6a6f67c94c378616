"""Error ranges of fills: features, the calibration table, its learning and its use (docs/methods.md)."""
