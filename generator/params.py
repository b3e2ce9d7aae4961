"""Declared parameters of a primitive: the CLI, ``generator list`` and help are built from them.

A parameter is a name, a kind and its constraints.  :func:`parse_arguments` turns the words of a
command line into keyword arguments for the primitive, with one-line errors that name the
parameter, the value and what was expected.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from engine.core.errors import UsageError
from engine.core.textnum import is_integer, is_number


@dataclass(frozen=True, slots=True)
class Param:
    """One positional parameter.

    kind:
        ``"float"`` (finite), ``"int"`` (plain decimal integer), ``"path"`` (a file to read) or
        ``"flag"`` (an optional literal word such as ``multi-textured``; the value is a bool).
    minimum / exclusive:
        numbers must be >= minimum, or > minimum when ``exclusive``.
    """

    name: str
    kind: str
    help: str
    minimum: float | None = None
    exclusive: bool = False

    @property
    def optional(self) -> bool:
        return self.kind == "flag"

    @property
    def metavar(self) -> str:
        return f"[{self.name}]" if self.optional else self.name.upper()

    @property
    def constraint(self) -> str:
        if self.minimum is None:
            return {"path": "file", "flag": "optional word"}.get(self.kind, "any")
        op = ">" if self.exclusive else ">="
        low = int(self.minimum) if float(self.minimum).is_integer() else self.minimum
        return f"{self.kind} {op} {low}"

    def convert(self, word: str, primitive: str):
        """The value of ``word`` for this parameter.  Raises UsageError."""
        where = f"{primitive}: {self.name}"
        if self.kind == "int":
            text = word.strip()
            if not is_integer(text):  # ASCII digits, one sign: not '+-5', '--5', '²'
                raise UsageError(f"{where} must be an integer, got '{word}'")
            value = int(text)
        elif self.kind == "float":
            if not is_number(word):  # float() also takes '1_0' and '٣'
                raise UsageError(f"{where} must be a number, got '{word}'")
            value = float(word)
            if not math.isfinite(value):
                raise UsageError(f"{where} must be a finite number, got '{word}'")
        else:
            return word
        if self.minimum is not None:
            if value < self.minimum or (self.exclusive and value == self.minimum):
                raise UsageError(f"{where} must be {self.constraint.split(' ', 1)[1]}, got {word}")
        return value


def Float(name: str, help: str, positive: bool = True, minimum: float | None = None) -> Param:
    """A finite float; positive (> 0) unless told otherwise."""
    if positive and minimum is None:
        return Param(name, "float", help, 0.0, exclusive=True)
    return Param(name, "float", help, minimum)


def Int(name: str, help: str, minimum: int = 1) -> Param:
    """An integer >= minimum (counts are at least 1)."""
    return Param(name, "int", help, minimum)


def Path(name: str, help: str) -> Param:
    return Param(name, "path", help)


def Flag(word: str, help: str) -> Param:
    """An optional literal word; the primitive receives ``word`` (dashes as underscores) = bool."""
    return Param(word, "flag", help)


def keyword(param: Param) -> str:
    return param.name.replace("-", "_")


def parse_arguments(primitive: str, params: tuple[Param, ...], words: list[str]) -> dict:
    """Keyword arguments for ``params`` from the command-line ``words`` (output path excluded).

    Optional flags match only their exact word, at their place in the order.

    Raises:
        UsageError: wrong count, bad value, a flag word where a number was expected.
    """
    required = [p for p in params if not p.optional]
    n_optional = len(params) - len(required)
    if not len(required) <= len(words) <= len(params):
        expected = " ".join(p.metavar for p in params)
        count = str(len(required)) + (f" to {len(params)}" if n_optional else "")
        raise UsageError(f"{primitive} takes {count} arguments before the output file "
                         f"({expected}), got {len(words)}")
    values: dict = {}
    spare = len(words) - len(required)  # how many optional flags are present
    pos = 0
    for p in params:
        if p.optional:
            present = spare > 0 and pos < len(words) and words[pos] == p.name
            if spare > 0 and pos < len(words) and not present and _is_word(words[pos]):
                raise UsageError(f"{primitive}: unknown option '{words[pos]}' "
                                 f"(expected '{p.name}' or nothing)")
            values[keyword(p)] = present
            if present:
                pos += 1
                spare -= 1
            continue
        if pos >= len(words):
            raise UsageError(f"{primitive}: missing {p.name}")
        values[keyword(p)] = p.convert(words[pos], primitive)
        pos += 1
    if pos != len(words):
        raise UsageError(f"{primitive}: unexpected argument '{words[pos]}'")
    return values


def _is_word(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return True
    return False
