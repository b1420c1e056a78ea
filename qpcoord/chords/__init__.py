"""qpcoord.chords."""
