"""The package version, in one place (part of every run's resume key)."""

__version__ = "0.1.0"
