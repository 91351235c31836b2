"""Errors a user can cause. Each message says what is wrong and what to do about it."""


class CourtsideError(Exception):
    """Base class of every error that bad input (not a bug) can cause."""


class InputFileError(CourtsideError):
    """A file is missing, unreadable, corrupt or malformed."""


class ImageError(InputFileError):
    """An image cannot be read, or its size does not match the others."""


class BoardNotFoundError(CourtsideError):
    """The calibration board was not found where it was needed."""


class CalibrationError(CourtsideError):
    """The views cannot support a calibration (too few, degenerate, diverged)."""


class FormatError(InputFileError):
    """A calibration file has missing, non-finite or inconsistent fields."""


class CancelledError(CourtsideError):
    """The user cancelled a long computation."""
