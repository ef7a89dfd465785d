"""Errors a user can cause (bad file, bad name, bad value): the CLI prints them on one line, exit code 2."""


class SpotterError(Exception):
    """A user-facing error; its message is one line that says what was wrong and where."""
