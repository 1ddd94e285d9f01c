"""Errors the harness reports to the user as one line, without a traceback."""

from __future__ import annotations


class InputError(ValueError):
    """Bad input from the user (suite file, command-line option, results folder).

    The message is complete and self-contained (it names the file and line, or the option);
    the command line prints it on one line and exits with code 2.
    """


class EnvironmentFailure(RuntimeError):
    """The environment failed, not the input: a tool missing (git), a disk full, a folder that
    cannot be written, a process that died. The command line prints the message on one line and
    exits with code 3.
    """
