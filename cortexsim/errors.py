"""Errors that cortexsim shows to users.

Every error a user can provoke with bad input (a malformed preset, an
impossible parameter, a NaN, a missing backend) is raised as one of these, with
a message that names the offending field and says what is allowed.  The CLI
prints ``str(err)`` alone, never a traceback.
"""

from __future__ import annotations


class CortexsimError(Exception):
    """Base class of all errors meant for the user."""


class ConfigError(CortexsimError, ValueError):
    """A configuration value is malformed or impossible.

    Parameters
    ----------
    field:
        Dotted path of the offending field, e.g. ``"train.sigma"``.
    message:
        What is wrong and what is allowed, e.g. ``"must be > 0, got -1"``.
    """

    def __init__(self, field: str, message: str):
        self.field = field
        self.message = message
        super().__init__(f"{field}: {message}")


class BackendError(CortexsimError, RuntimeError):
    """The requested compute backend (Taichi arch) is not available."""


class RenderingError(CortexsimError, RuntimeError):
    """No working OpenGL for offscreen rendering; the message says what to install."""


def run_subcommands(register, description: str, argv=None) -> int:
    """A module's subcommands run on their own (``python -m ...``), with the main CLI's error style.

    ``register(subparsers)`` adds the subcommands, each setting ``func``; a :class:`CortexsimError`
    becomes one ``error: ...`` line on stderr and exit status 2, as ``cortexsim`` itself does.
    """
    import argparse
    import sys

    parser = argparse.ArgumentParser(prog="cortexsim", description=description)
    register(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except CortexsimError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
