"""The one exception type for bad input."""


class InputError(ValueError):
    """Bad input: a one-line message naming the problem.  The CLI exits with status 2."""
