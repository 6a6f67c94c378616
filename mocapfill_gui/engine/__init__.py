"""Qt-free fill methods: classic fills, prior database, neighbour search, solver, auto choice."""
