"""The versions: this package's and that of the specification it implements."""

__version__ = "0.1.0"
"""The version of this package (``pyproject.toml`` reads it from here)."""

SPEC_VERSION = "0.7.0"
"""The version of ``spec/`` that this code implements; test vectors carry it."""
