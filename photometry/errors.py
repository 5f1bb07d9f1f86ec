"""Errors and warnings raised while reading photometric files."""

import warnings


class PhotometryError(ValueError):
    """A photometric file that cannot be read, with the file and line at fault."""

    def __init__(self, message, path=None, line=None):
        self.path = None if path is None else str(path)
        self.line = line
        self.reason = message
        where = self.path or "<data>"
        if line is not None:
            where = f"{where}:{line}"
        super().__init__(f"{where}: {message}")


class PhotometryWarning(UserWarning):
    """Suspicious but usable photometric data."""


def warn(messages, message, path=None):
    """Record a warning on the model under construction and emit it."""
    text = f"{path}: {message}" if path is not None else message
    messages.append(message)
    warnings.warn(text, PhotometryWarning, stacklevel=3)
