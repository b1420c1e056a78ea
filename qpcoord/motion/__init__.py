"""qpcoord.motion.base."""
