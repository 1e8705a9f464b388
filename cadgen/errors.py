"""One exception family for everything a user can get wrong.

The CLI turns any :class:`CadgenError` into a single line on stderr and exit status 2; anything
else is a bug and keeps its traceback.
"""

from __future__ import annotations


class CadgenError(Exception):
    """Base of all user-facing errors (bad templates, bad options, impossible designs)."""

    exit_code = 2


class DesignError(CadgenError):
    """A template or design value is malformed or out of range.

    The message always names where (file and field), the offending value and what is allowed.
    """

    def __init__(self, where: str, field: str, value: object, allowed: str):
        self.where = where
        self.field = field
        self.value = value
        self.allowed = allowed
        super().__init__(f"{where}: {field} = {_show(value)}: {allowed}")

    def __reduce__(self):  # so that it crosses a process boundary (a worker's error) intact
        return type(self), (self.where, self.field, self.value, self.allowed)


class StageError(CadgenError):
    """A pipeline stage could not complete for a reason the user can act on."""

    def __init__(self, stage: str, message: str):
        self.stage = stage
        self.message = message
        super().__init__(f"[{stage}] {message}")

    def __reduce__(self):  # so that it crosses a process boundary (a worker's error) intact
        return type(self), (self.stage, self.message)


def _show(value: object) -> str:
    """Render a value compactly for an error line (floats without noise, lists inline)."""
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_show(v) for v in value) + "]"
    if isinstance(value, str):
        return repr(value)
    if value is None:
        return "(missing)"
    return repr(value)
