"""The one exception the package raises for anything a user can act on."""


class FillError(ValueError):
    """A hole cannot be filled as asked.

    The message names the shape, loop, edge or option at fault and what to do
    about it.  It is a ``ValueError``, so ``except ValueError`` also catches it.
    """


class FillWarning(UserWarning):
    """A fill was made but misses a tolerance asked of it (with ``strict=False``).

    The message names the hole, the edge or constraint and the figures; filter it
    with ``warnings.simplefilter("error", FillWarning)`` to make it an error, or pass
    ``strict=True``.
    """


class ReadWarning(UserWarning):
    """A file was read, but OCCT skipped part of it (entities it failed to load).

    The message names the file, how many entities were skipped and the first reason;
    the shape is what OCCT transferred from the rest.
    """
