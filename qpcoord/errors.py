"""Exceptions raised by qpcoord.

Every error a user can cause carries a one-line message that names the file, the field and the
reason, so that the command-line tool can print it as is and exit with code 2.
"""

from __future__ import annotations


class QpcoordError(Exception):
    """Base class of every error qpcoord raises on purpose."""


class ScenarioError(QpcoordError):
    """An invalid scenario: ``<file>: <field path>: <reason>``."""

    def __init__(self, source: str, field: str, reason: str) -> None:
        self.source = source
        self.field = field
        self.reason = reason
        super().__init__(f"{source}: {field}: {reason}" if field else f"{source}: {reason}")

    def __reduce__(self) -> tuple[type[ScenarioError], tuple[str, str, str]]:
        """Pickled with its three parts (a worker process hands it back whole)."""
        return (type(self), (self.source, self.field, self.reason))


class RunTimeout(QpcoordError):
    """A run that did not finish within its wall-clock budget."""


class UnsupportedError(QpcoordError):
    """A valid request that this version of qpcoord cannot carry out."""
