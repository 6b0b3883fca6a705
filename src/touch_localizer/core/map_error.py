"""The error every malformed map raises (its own module so that the map format and the
felt map can both raise it without importing each other)."""


class MapError(ValueError):
    """A map file or map object is malformed; the message names the file and the problem."""
