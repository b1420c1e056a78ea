"""qpcoord.results.run."""
