"""Errors a user can cause. The CLI prints them on one line and exits with code 2."""


class TaptrajError(Exception):
    """A problem with the user's input or request (bad file, unreachable goal, failed solve)."""


class ConfigError(TaptrajError):
    """A YAML file or block is malformed; the message names the file and the key path."""


class InfeasibleError(TaptrajError):
    """The requested motion cannot be produced; the message says why and what is nearest."""


class SolveError(TaptrajError):
    """A numerical solve did not converge; the message says which and how far it got."""
