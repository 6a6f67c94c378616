"""The fault campaign's generators, importable by the tests (small runs) and runnable as a script."""
