"""qpcoord.output."""
