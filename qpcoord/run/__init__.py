"""qpcoord.run."""
