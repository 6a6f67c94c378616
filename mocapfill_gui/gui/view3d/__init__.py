"""The 3-D view of the current frame, its controls and legend, and the neighbour poses beside it."""
