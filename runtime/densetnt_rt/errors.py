"""Errors a user can meet, each rendered as one line that names the file and the field."""

from __future__ import annotations


class DenseTNTError(Exception):
    """Base class of every error the runtime raises on purpose (never a bug)."""


class InputError(DenseTNTError):
    """A user's file is unreadable or invalid.

    Rendered as ``"<file>: <field>: <reason>"`` (``field`` may be empty for whole-file problems).
    """

    def __init__(self, path: str, field: str, reason: str) -> None:
        self.path = str(path)
        self.field = field
        self.reason = reason
        super().__init__(self.line())

    def line(self) -> str:
        parts = [self.path]
        if self.field:
            parts.append(self.field)
        parts.append(self.reason)
        return ": ".join(parts)


class ModelError(DenseTNTError):
    """A model bundle or pack is missing, tampered with, or does not match its manifest."""


class ConfigError(DenseTNTError):
    """A configuration value is out of range or of the wrong type."""
