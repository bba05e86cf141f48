"""What every subcommand shares: the user-error type and small argument parsers."""

from __future__ import annotations


class CliError(Exception):
    """An error the user can fix; reported as one line with exit status ``status``."""

    def __init__(self, message: str, status: int = 2) -> None:
        super().__init__(message)
        self.status = status
