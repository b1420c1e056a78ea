"""Outside worlds that talk to a :class:`~qpcoord.run.coordinator.Coordinator`."""
