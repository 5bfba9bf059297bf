"""One small error hierarchy for the whole package.

Every message names the offending element ("panel 12 repeats vertex 4"),
so a user can find it in the file or the model.
"""


class OrigamiError(Exception):
    """Base class of every error this package raises on purpose."""


class InvalidSurfaceError(OrigamiError, ValueError):
    """The vertices and panels do not form a valid polyhedral surface."""


class FileFormatError(OrigamiError, ValueError):
    """A file could not be read or written: malformed, missing data, wrong types.

    The message says what is wrong and where (file, key, index).
    """


class SolverError(OrigamiError, RuntimeError):
    """A solve or a drag step did not converge or cannot be satisfied."""


class OrigamiWarning(UserWarning):
    """Something suspicious that does not stop the computation (e.g. an unused vertex)."""
