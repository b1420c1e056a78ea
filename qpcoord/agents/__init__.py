"""Robot kinds: every kind of robot a run coordinates, behind one protocol (:mod:`.protocol`)."""
