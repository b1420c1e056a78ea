"""The safety layer: one barrier QP over all robots every sampling time (docs/safety.md)."""
