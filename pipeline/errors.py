"""The one base of every error Ringside raises on bad input.

The command line turns a :class:`RingsideError` into one ``error:`` line and exit code 1;
any other exception is a bug and keeps its traceback.
"""

from __future__ import annotations


class RingsideError(ValueError):
    """Bad input (a file, an option, a params key); the message names it and what was expected."""
