"""argparse ``type=`` converters for numbers with a range: one rule for every option (a number
that does not parse, or lies outside the range, is a usage error naming the option's rule)."""
from __future__ import annotations

import argparse
import math
from typing import Callable, TypeVar

N = TypeVar("N", int, float)


def number_type(convert: Callable[[str], N], accept: Callable[[N], bool], not_a_number: str,
                out_of_range: str, name: str) -> Callable[[str], N]:
    """A converter: ``convert(text)``, kept if ``accept(value)``. The messages are format strings
    of ``text`` and ``value``; ``name`` is the converter's name (argparse shows it)."""
    def parse(text: str) -> N:
        try:
            value = convert(text)
        except ValueError:
            raise argparse.ArgumentTypeError(not_a_number.format(text=text)) from None
        if not accept(value):
            raise argparse.ArgumentTypeError(out_of_range.format(text=text, value=value))
        return value
    parse.__name__ = parse.__qualname__ = name
    return parse


def finite_positive(value: float) -> bool:
    return math.isfinite(value) and value > 0


def finite_non_negative(value: float) -> bool:
    return math.isfinite(value) and value >= 0
