"""The command line's own input error (shared by ``commands`` and the commands in modules of their own)."""


class InputError(ValueError):
    """Bad command-line input (not in a case file): reported with exit status 2."""


__all__ = ["InputError"]
