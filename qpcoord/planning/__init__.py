"""qpcoord.planning.levels."""
