"""hyq-log: watch and analyse the project's LCM traffic (tools/log/README.md)."""


class UsageError(Exception):
    """A bad option value (exit status 2)."""
