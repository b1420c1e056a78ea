"""qpcoord.world."""
