"""Reading and validating TOML tables at the boundary, with errors that name file, field and rule.

A ``Table`` wraps one TOML table and its dotted path. Each accessor checks one key's type and
rule and remembers that the key was read; ``finish()`` rejects any key that was not read, so a
misspelt key is an error rather than a silently ignored setting.
"""
from __future__ import annotations

import math

_REQUIRED = object()


class CaseError(ValueError):
    """Bad input in a case file: ``str(err)`` is one line naming the file, the field and the rule."""

    def __init__(self, file, message: str):
        self.file = str(file)
        super().__init__(f"{self.file}: {message}")


class Table:
    """A TOML table being validated.

    Parameters
    ----------
    data : dict
        The parsed table.
    path : str
        Dotted name of the table ("" for the top level).
    file : str
        Case-file name for error messages.
    """

    def __init__(self, data, path: str, file: str):
        if not isinstance(data, dict):
            raise CaseError(file, f"`{path}` must be a table, got {type(data).__name__}")
        self.data, self.path, self.file = data, path, file
        self._seen: set[str] = set()

    def field(self, key: str) -> str:
        return f"{self.path}.{key}" if self.path else key

    def error(self, key: str, rule: str) -> CaseError:
        return CaseError(self.file, f"`{self.field(key)}` {rule}")

    def has(self, key: str) -> bool:
        return key in self.data

    def _get(self, key, default):
        self._seen.add(key)
        if key not in self.data:
            if default is _REQUIRED:
                raise self.error(key, "is required")
            return default
        return self.data[key]

    def number(self, key, default=_REQUIRED, *, low=None, high=None, low_open=False, high_open=False):
        """A finite real number within optional bounds."""
        value = self._get(key, default)
        if value is default and key not in self.data:
            return value
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.error(key, f"must be a number, got {_show(value)}")
        if not math.isfinite(value):
            raise self.error(key, f"must be finite, got {value}")
        _check_bounds(self, key, float(value), low, high, low_open, high_open)
        return float(value)

    def integer(self, key, default=_REQUIRED, *, low=None, high=None):
        value = self._get(key, default)
        if value is default and key not in self.data:
            return value
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(key, f"must be an integer, got {_show(value)}")
        _check_bounds(self, key, value, low, high, False, False)
        return value

    def string(self, key, default=_REQUIRED, *, choices=None):
        value = self._get(key, default)
        if value is default and key not in self.data:
            return value
        if not isinstance(value, str):
            raise self.error(key, f"must be a string, got {_show(value)}")
        if choices is not None and value not in choices:
            raise self.error(key, f"must be one of {', '.join(map(repr, choices))}, got {value!r}")
        return value

    def boolean(self, key, default=_REQUIRED):
        value = self._get(key, default)
        if value is default and key not in self.data:
            return value
        if not isinstance(value, bool):
            raise self.error(key, f"must be true or false, got {_show(value)}")
        return value

    def numbers(self, key, default=_REQUIRED, *, min_len=1, low=None, low_open=False):
        """A list of finite numbers."""
        value = self._get(key, default)
        if value is default and key not in self.data:
            return value
        if not isinstance(value, list) or len(value) < min_len:
            raise self.error(key, f"must be a list of at least {min_len} numbers, got {_show(value)}")
        out = []
        for v in value:
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise self.error(key, f"must hold finite numbers only, got {_show(v)}")
            _check_bounds(self, key, float(v), low, None, low_open, False)
            out.append(float(v))
        return out

    def matrix(self, key, default=_REQUIRED):
        """A list of equal-length lists of finite numbers."""
        value = self._get(key, default)
        if value is default and key not in self.data:
            return value
        if not isinstance(value, list) or not value or not all(isinstance(r, list) for r in value):
            raise self.error(key, "must be a list of rows (lists of numbers)")
        width = len(value[0])
        for row in value:
            if len(row) != width or not row:
                raise self.error(key, "must have rows of equal, non-zero length")
            for v in row:
                if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                    raise self.error(key, f"must hold finite numbers only, got {_show(v)}")
        return [[float(v) for v in row] for row in value]

    def raw(self, key, default=_REQUIRED):
        return self._get(key, default)

    def table(self, key, default=_REQUIRED):
        value = self._get(key, default)
        if value is default and key not in self.data:
            return value
        return Table(value, self.field(key), self.file)

    def tables(self, key, default=_REQUIRED):
        """An array of tables ([[key]] in TOML)."""
        value = self._get(key, default)
        if value is default and key not in self.data:
            return value
        if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
            raise self.error(key, "must be an array of tables ([[...]])")
        return [Table(v, f"{self.field(key)}[{i}]", self.file) for i, v in enumerate(value)]

    def finish(self) -> None:
        """Reject keys that were never read."""
        unknown = sorted(set(self.data) - self._seen)
        if unknown:
            where = f"`{self.path}`" if self.path else "the top level"
            raise CaseError(self.file, f"unknown key `{self.field(unknown[0])}` in {where}"
                            + (f" (and {len(unknown) - 1} more)" if len(unknown) > 1 else ""))


def _check_bounds(table, key, value, low, high, low_open, high_open):
    if low is not None and (value < low or (low_open and value == low)):
        raise table.error(key, f"must be {'>' if low_open else '>='} {low}, got {value}")
    if high is not None and (value > high or (high_open and value == high)):
        raise table.error(key, f"must be {'<' if high_open else '<='} {high}, got {value}")


def _show(value) -> str:
    text = repr(value)
    return f"{text[:40]}... ({type(value).__name__})" if len(text) > 40 else f"{text} ({type(value).__name__})"
