"""Command-line input errors: reported in one line, exit status 2.

The leaf that every command's module imports (:mod:`seqq.experiments.cli`,
:mod:`seqq.experiments.reproduce`, the report commands), so that none of them imports another.
"""

from __future__ import annotations

import argparse
import difflib
import importlib
import os
import sys
from pathlib import Path
from types import ModuleType

from seqq.atomic import reason

__all__ = ["EXIT_BAD_INPUT", "Parser", "UsageError", "output_file", "output_folder"]

EXIT_BAD_INPUT = 2


class UsageError(Exception):
    """Bad input on the command line: reported in one line, exit status 2."""


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line and exit with status 2."""

    def error(self, message: str) -> None:
        """Raise :class:`UsageError` instead of printing the usage and exiting.

        An unknown option gets the nearest known one as a hint: ``--n_predators`` (a model
        parameter written as in Python) or ``--n-predatorz`` is ``--n-predators``. (A prefix
        such as ``--n-predator`` never gets here: argparse takes it as the option.)
        """
        if message.startswith("unrecognized arguments:"):
            hints = {}
            for word in message.partition(":")[2].split():
                guess = self._nearest_option(word)
                if guess is not None:
                    hints[word.partition("=")[0]] = guess
            if len(hints) == 1:
                message += f"; did you mean {next(iter(hints.values()))}?"
            elif hints:
                pairs = ", ".join(f"{guess} for {word}" for word, guess in hints.items())
                message += f"; did you mean {pairs}?"
        raise UsageError(message)

    def _nearest_option(self, word: str) -> str | None:
        """The known option the unknown ``word`` (``--option[=value]``) most likely is."""
        if not word.startswith("--"):
            return None
        name = word.partition("=")[0]
        known = [o for o in self._option_string_actions if o.startswith("--")]
        dashed = name[:2] + name[2:].replace("_", "-")
        if dashed in known:
            return dashed
        close = difflib.get_close_matches(dashed, known, n=1, cutoff=0.8)
        return close[0] if close else None


def import_module_here(module_name: str) -> ModuleType:
    """Import ``module_name``, finding it in the current folder too (``--model``, sweep files).

    A console script does not put the current folder on ``sys.path``; spawned workers
    inherit ``sys.path``, so they find the module too.
    """
    try:
        return importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        cwd = os.getcwd()
        top = module_name.partition(".")[0]
        if exc.name != top or cwd in sys.path or "" in sys.path:
            raise
        sys.path.insert(0, cwd)
        return importlib.import_module(module_name)


def output_folder(path: str | os.PathLike[str], flag: str) -> Path:
    """The folder ``path``, created if it is missing, before a command runs anything into it.

    So that a folder that cannot be written is one line naming ``flag`` (:class:`UsageError`)
    before the run, not a traceback after it, with the run's data lost.
    """
    folder = Path(path)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise UsageError(
            f"{flag} must be a folder, actual value: {str(folder)!r} is a file"
        ) from None
    except OSError as exc:
        raise UsageError(
            f"{flag}: cannot create the folder {str(folder)!r}: {reason(exc)}"
        ) from None
    if not os.access(folder, os.W_OK | os.X_OK):
        raise UsageError(
            f"{flag}: cannot write into the folder {str(folder)!r}: permission denied"
        )
    return folder


def output_file(path: str | os.PathLike[str], flag: str) -> Path:
    """The file ``path`` checked before a command runs: not a folder, in a writable folder.

    Raises:
        UsageError: One line naming ``flag`` and what is wrong.
    """
    file = Path(path)
    folder = file.parent
    if file.is_dir():
        raise UsageError(f"{flag}: cannot write {str(file)!r}: it is a folder")
    if not folder.is_dir():
        raise UsageError(f"{flag}: folder {str(folder)!r} does not exist")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise UsageError(f"{flag}: cannot write {str(file)!r}: its folder cannot be written")
    return file
