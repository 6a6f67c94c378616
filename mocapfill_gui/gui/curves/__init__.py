"""The selected marker's x/y/z curves, its speed and acceleration, the other candidate, local tests."""
