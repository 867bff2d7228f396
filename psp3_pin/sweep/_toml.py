"""Reading a TOML configuration with one-line errors (private to :mod:`psp3_pin.sweep`).

:func:`read` parses the file (:mod:`tomllib`); :class:`Table` reads typed entries from one of
its tables and refuses unknown keys and wrong types, naming the file, the table and the key.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Iterable, Mapping
from pathlib import Path

from noc.errors import shown

from .._io import short
from ..errors import UsageError

__all__ = ["ConfigError", "Table", "is_number", "read"]


class ConfigError(UsageError):
    """A sweep or campaign configuration is not valid (exit status 2, before any work)."""


def read(path: str | Path) -> tuple[dict, str]:
    """The parsed TOML file and its text.

    Raises:
        ConfigError: the file does not exist, cannot be read, is not valid TOML, or is nested
            too deeply for the parser.
    """
    p = Path(path)
    if p.is_dir():
        raise ConfigError(f"--config {short(p)} is a directory; give a TOML file")
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(f"--config {short(p)} does not exist; give a TOML file (see "
                          "examples/sweep.toml)") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"cannot read --config {short(p)} ({exc}); give a UTF-8 TOML file"
                          ) from None
    try:
        return tomllib.loads(text), text
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{short(p)}: not valid TOML ({shown(str(exc), 200)})") from None
    except RecursionError:
        raise ConfigError(f"{short(p)}: not a configuration: its TOML is nested too deeply "
                          "(a configuration is nested 2 levels)") from None


def is_number(value: object) -> bool:
    """Whether a TOML value is a finite int or float (booleans are not numbers)."""
    return (not isinstance(value, bool) and isinstance(value, (int, float))
            and math.isfinite(value))


class Table:
    """Typed access to one table of a configuration, with errors naming it.

    Args:
        where: the file, for messages.
        name: the table's name, e.g. ``"sweep"``.
        data: the table (``None``: absent, read as empty).
        known: the keys it may hold.
    """

    def __init__(self, where: str, name: str, data: object, known: Iterable[str]):
        self.where, self.name = where, name
        if data is None:
            data = {}
        if not isinstance(data, Mapping):
            raise self.error(f"[{name}] must be a table, got {type(data).__name__}")
        self.data = dict(data)
        unknown = sorted(set(self.data) - set(known))
        if unknown:
            raise self.error(f"[{name}] has unknown key {shown(unknown[0])}; valid keys: "
                             + ", ".join(known))

    def error(self, text: str) -> ConfigError:
        """A :class:`ConfigError` with the file in front."""
        return ConfigError(f"{self.where}: {text}")

    def has(self, key: str) -> bool:
        """Whether ``key`` is given."""
        return key in self.data

    def number(self, key: str, default: float | None, low: float = -math.inf,
               high: float = math.inf, *, low_open: bool = False, unit: str = "") -> float:
        """A finite number within [low, high] (``(low`` with ``low_open``)."""
        value = self.data.get(key, default)
        if value is None:
            what = f"a number [{unit}]" if unit else "a number"
            raise self.error(f"[{self.name}] needs {key} ({what})")
        ok = is_number(value) and (value > low if low_open else value >= low) and value <= high
        if not ok:
            lb = "(" if low_open else "["
            raise self.error(f"[{self.name}] {key} = {shown(value)}: expected a number in "
                             f"{lb}{low:g}, {high:g}]" + (f" [{unit}]" if unit else ""))
        return float(value)

    def integer(self, key: str, default: int, low: int, high: int) -> int:
        """An integer within [low, high]."""
        value = self.data.get(key, default)
        if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
            raise self.error(f"[{self.name}] {key} = {shown(value)}: expected an integer in "
                             f"[{low:,}, {high:,}]")
        return value

    def boolean(self, key: str, default: bool) -> bool:
        """True or false."""
        value = self.data.get(key, default)
        if not isinstance(value, bool):
            raise self.error(f"[{self.name}] {key} = {shown(value)}: expected true or false")
        return value

    def string(self, key: str, default: str, choices: Iterable[str]) -> str:
        """One of ``choices``."""
        value = self.data.get(key, default)
        choices = tuple(choices)
        if value not in choices:
            raise self.error(f"[{self.name}] {key} = {shown(value)}: expected one of "
                             + ", ".join(choices))
        return value

    def strings(self, key: str, default: tuple[str, ...]) -> tuple[str, ...]:
        """A non-empty list of strings (a single string is a list of one)."""
        value = self.data.get(key, list(default))
        if isinstance(value, str):
            value = [value]
        if not isinstance(value, list) or not value \
                or not all(isinstance(v, str) and v.strip() for v in value):
            raise self.error(f"[{self.name}] {key} = {shown(value)}: expected a non-empty list "
                             "of names")
        return tuple(value)
