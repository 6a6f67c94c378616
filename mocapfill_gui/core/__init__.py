"""Qt-free model of a take: C3D reading and writing, gap detection, review session."""
