"""Line-aware tokenising shared by the IES and EULUMDAT readers."""

import math
import re

import numpy as np

from .errors import PhotometryError

_SPLIT = re.compile(r"[\s,;]+")
# Largest count of angles or candela values a real file could plausibly hold;
# it bounds the allocation a corrupted header can ask for.
MAX_VALUES = 4_000_000


def split_lines(text):
    """Split on CRLF, CR or LF; a Ctrl-Z (DOS end of file) ends the text."""
    text = text.split("\x1a", 1)[0]
    return re.split(r"\r\n|\r|\n", text)


def decode(raw):
    """Decode header text: UTF-8, then Shift-JIS, then CP1252/Latin-1, which never fails."""
    for encoding in ("utf-8", "shift_jis", "cp1252"):
        try:
            return raw.decode(encoding)
        except UnicodeDecodeError:
            continue
    return raw.decode("latin-1")


def text_lines(path, data, kind):
    """The lines of a photometric text file (`data` as bytes, or read from `path`);
    empty or binary input is a PhotometryError naming what was expected."""
    if data is None:
        with open(path, "rb") as f:
            data = f.read()
    raw = data
    if not raw.strip():
        raise PhotometryError(f"empty file: expected {kind} header", path, 1)
    if b"\x00" in raw[:4096]:
        raise PhotometryError(f"binary data: expected {kind} text file", path, 1)
    return split_lines(decode(raw))


class TokenStream:
    """Numbers read across lines, each remembering the line it came from."""

    def __init__(self, lines, first_line, path):
        self.path = path
        self.tokens = []
        for offset, line in enumerate(lines):
            for tok in _SPLIT.split(line.strip()):
                if tok:
                    self.tokens.append((tok, first_line + offset))
        self.pos = 0
        self.last_line = self.tokens[-1][1] if self.tokens else first_line

    def _next(self, what):
        if self.pos >= len(self.tokens):
            raise PhotometryError(f"unexpected end of file: expected {what}", self.path, self.last_line)
        tok, line = self.tokens[self.pos]
        self.pos += 1
        return tok, line

    def line(self):
        """Line number of the next token (or of the end of the file)."""
        return self.tokens[self.pos][1] if self.pos < len(self.tokens) else self.last_line

    def number(self, what):
        tok, line = self._next(what)
        try:
            value = float(tok)
        except ValueError:
            raise PhotometryError(f"expected {what} (a number), found {tok!r}", self.path, line) from None
        if not math.isfinite(value):
            raise PhotometryError(f"expected {what} (a finite number), found {tok!r}", self.path, line)
        return value

    def integer(self, what, minimum=None, maximum=None):
        tok, line = self._next(what)
        try:
            value = float(tok)
        except ValueError:
            raise PhotometryError(f"expected {what} (an integer), found {tok!r}", self.path, line) from None
        if not math.isfinite(value) or value != int(value):
            raise PhotometryError(f"expected {what} (an integer), found {tok!r}", self.path, line)
        value = int(value)
        if minimum is not None and value < minimum:
            raise PhotometryError(f"expected {what} >= {minimum}, found {value}", self.path, line)
        if maximum is not None and value > maximum:
            raise PhotometryError(f"expected {what} <= {maximum}, found {value}", self.path, line)
        return value

    def numbers(self, count, what):
        """`count` finite numbers as a float64 array (bulk conversion, exact error on failure)."""
        end = self.pos + count
        chunk = self.tokens[self.pos:end]
        try:
            values = np.array([tok for tok, _ in chunk], dtype=np.float64)
            ok = len(chunk) == count and bool(np.all(np.isfinite(values)))
        except ValueError:
            ok = False
        if ok:
            self.pos = end
            return values
        return np.array([self.number(f"{what} ({i + 1} of {count})") for i in range(count)])

    def rest(self):
        """Tokens left after the declared data."""
        return self.tokens[self.pos:]
