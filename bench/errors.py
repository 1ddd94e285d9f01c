"""Errors the harness reports to the user as one line, without a traceback, and their exit codes.

Exit codes of the ``trajbench`` command: 0 ok; 1 a regression or a failed check; 2 bad input
(:class:`InputError`); 3 the environment failed (:class:`EnvironmentFailure`: disk full,
permission denied, workers that cannot start, a lost cluster); 130 interrupted.
"""

from __future__ import annotations

import errno

OK, REGRESSION, BAD_INPUT, ENVIRONMENT, INTERRUPTED = 0, 1, 2, 3, 130

#: errno values that say the machine, not the user's input, is at fault
_ENVIRONMENT_ERRNOS = frozenset({errno.ENOSPC, errno.EDQUOT, errno.EACCES, errno.EPERM, errno.EROFS, errno.EIO,
                                 errno.EMFILE, errno.ENFILE, errno.ENOMEM, errno.EAGAIN, errno.EBUSY})


class InputError(ValueError):
    """Bad input from the user (suite file, command-line option, results folder).

    The message is complete and self-contained (it names the file and line, or the option);
    the command line prints it on one line and exits with code 2.
    """


class EnvironmentFailure(RuntimeError):
    """The environment failed, not the input: a tool missing (git), the disk full, a file or
    folder that cannot be written, worker processes that cannot start, a cluster lost.

    Not the user's input and not a method's result: the command line prints the message on one
    line and exits with code 3; in a sweep the runs stored so far are kept, and ``--resume``
    finishes it once the cause is gone.
    """


class HarnessDefect(RuntimeError):
    """trajbench contradicted itself (e.g. a judge-feasible run below the certified bound): a
    defect of the judge or the bound, reported loudly, never stored as a result (exit code 1)."""


def os_failure(error: OSError, what: str) -> Exception:
    """The error to raise for ``error`` (an OSError) met while doing ``what`` (e.g. "cannot
    write x.npz"): an :class:`EnvironmentFailure` for a full disk, missing permission, an I/O
    error and the like, else an :class:`InputError` (a path that does not exist, is a file ...)."""
    reason = error.strerror or str(error) or type(error).__name__
    if error.errno in _ENVIRONMENT_ERRNOS or error.errno is None:
        return EnvironmentFailure(f"{what}: {reason}")
    return InputError(f"{what}: {reason}")
