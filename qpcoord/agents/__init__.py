"""qpcoord.agents.legacy."""
