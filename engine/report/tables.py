"""Markdown tables and the number formats the report's tables share.

A table is a header (column names) plus rows of already formatted cells; numbers are formatted
by the helpers here so that every section writes errors, times and counts the same way.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

#: An error at or below this is float64 rounding: the tessellation is exact there.
ROUNDING = 1e-13


def markdown_table(columns: Sequence[str], rows: Sequence[Sequence[object]]) -> str:
    """A GitHub Markdown table: the first column left-aligned, the others right-aligned.

    >>> print(markdown_table(("n", "err"), [(8, "1.0e-02")]))
    | n | err |
    |:--|--:|
    | 8 | 1.0e-02 |
    """
    def line(cells):
        return "| " + " | ".join(str(c).replace("|", "\\|") for c in cells) + " |"

    rule = "|" + "|".join(":--" if k == 0 else "--:" for k in range(len(columns))) + "|"
    return "\n".join([line(columns), rule, *(line(r) for r in rows)])


def sci(value: float | None, digits: int = 2) -> str:
    """Scientific notation, '-' for a missing value, '0' for an exact zero.

    >>> sci(0.000123), sci(None), sci(0.0)
    ('1.23e-04', '-', '0')
    """
    if value is None:
        return "-"
    if value == 0:
        return "0"
    return f"{value:.{digits}e}"


def ms(seconds: float) -> str:
    """Seconds as milliseconds with three significant digits.

    >>> ms(0.01234), ms(0.2), ms(3.5e-5)
    ('12.3', '200', '0.035')
    """
    value = seconds * 1e3
    if value >= 100:
        return f"{value:.0f}"
    return f"{value:.3g}" if value >= 1 else f"{value:.2g}"


def order(prev: float | None, cur: float | None, n_prev: float, n: float) -> str:
    """Observed convergence order log(prev / cur) / log(n / n_prev); '-' where either error is
    missing or at rounding level.

    >>> order(1e-2, 2.5e-3, 8, 16)
    '2.00'
    """
    if prev is None or cur is None or prev <= ROUNDING or cur <= ROUNDING or n == n_prev:
        return "-"
    return f"{math.log(prev / cur) / math.log(n / n_prev):.2f}"
