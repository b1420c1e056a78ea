"""qpcoord.batch.batch."""
