"""The one exception the package raises for anything a user can act on."""


class FillError(ValueError):
    """A hole cannot be filled as asked.

    The message names the shape, loop, edge or option at fault and what to do
    about it.  It is a ``ValueError``, so ``except ValueError`` also catches it.
    """
