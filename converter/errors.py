"""The one exception type that reaches the user as a one-line message."""

from __future__ import annotations


class ConversionError(Exception):
    """A problem with the input or the output that the user can act on.

    ``source`` is the file the problem is in and ``line`` the 1-based line,
    when there is one; ``str(error)`` is the one-line ``FILE:LINE: message``.
    """

    def __init__(self, message: str, source: str | None = None, line: int | None = None):
        super().__init__(message)
        self.message = message
        self.source = source
        self.line = line

    def __str__(self) -> str:
        where = self.source or ""
        if where and self.line is not None:
            where = f"{where}:{self.line}"
        return f"{where}: {self.message}" if where else self.message
