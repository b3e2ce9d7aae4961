"""What both command lines take as an integer and as a number.

Python's ``int()`` and ``float()`` take more than a user means: other scripts' digits (``٣``),
superscripts pass ``str.isdigit`` and then fail ``int`` (``²``), underscores (``1_0``) are
accepted, ``+-5`` reaches ``int`` and raises.  Arguments are matched against these first: ASCII
digits, at most one sign, an optional exponent.
"""

from __future__ import annotations

import re

INTEGER = re.compile(r"[+-]?[0-9]+", re.ASCII)
NUMBER = re.compile(r"[+-]?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][+-]?[0-9]+)?|[+-]?(inf|infinity|nan)",
                    re.ASCII | re.IGNORECASE)


def is_integer(text: str) -> bool:
    return INTEGER.fullmatch(text.strip()) is not None


def is_number(text: str) -> bool:
    """A decimal number as written on a command line (inf and nan too: callers refuse them)."""
    return NUMBER.fullmatch(text.strip()) is not None
