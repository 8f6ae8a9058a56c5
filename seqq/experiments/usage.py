"""Command-line input errors: reported in one line, exit status 2.

The leaf that every command's module imports (:mod:`seqq.experiments.cli`,
:mod:`seqq.experiments.reproduce`, the report commands), so that none of them imports another.
"""

from __future__ import annotations

import argparse

__all__ = ["EXIT_BAD_INPUT", "Parser", "UsageError"]

EXIT_BAD_INPUT = 2


class UsageError(Exception):
    """Bad input on the command line: reported in one line, exit status 2."""


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line and exit with status 2."""

    def error(self, message: str) -> None:
        """Raise :class:`UsageError` instead of printing the usage and exiting."""
        raise UsageError(message)
