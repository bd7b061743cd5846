"""Errors a user can cause: one line, naming the field and the fix."""


class UserError(Exception):
    """A problem with the user's input; the CLI prints it on one line and exits with ``exit_code``."""

    def __init__(self, message: str, exit_code: int = 2) -> None:
        super().__init__(message)
        self.exit_code = exit_code
