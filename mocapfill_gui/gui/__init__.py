"""All Qt code: a thin layer over the Qt-free core (take, review session) and engine (fills)."""
