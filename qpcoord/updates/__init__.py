"""qpcoord.updates.registry."""
