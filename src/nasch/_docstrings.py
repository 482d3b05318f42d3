"""Shared pieces of NumPy-style docstrings, filled in by one decorator.

Several public functions document the same parameters in the same words (``vmax``, ``p``,
``density`` of every theory, the ring options of ``simulate`` and ``spacetime``). Writing them
once keeps them from drifting apart. A line holding only ``{{name}}`` in a docstring is
replaced by the entry ``name`` of :data:`PARAMETERS` (or of the decorator's keywords),
indented like the placeholder; ``{{vmax, p, density}}`` puts several entries in turn.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from typing import TypeVar

__all__ = ["PARAMETERS", "fill_doc"]

F = TypeVar("F", bound=Callable)

#: Parameter descriptions shared by several public functions (numpydoc, unindented).
PARAMETERS: dict[str, str] = {
    "vmax": "vmax : int\n    Maximum velocity, ``>= 1``.",
    "p": "p : float\n    Braking probability in [0, 1].",
    "p_open": "p : float\n    Braking probability, ``0 < p < 1``.",
    "density": (
        "density : float or sequence of float\n"
        "    Car density ``c`` in [0, 1]; a sequence gives one result per value, in the given\n"
        "    order."
    ),
}

_PLACEHOLDER = re.compile(r"^([ \t]*)\{\{(\w+(?:[ \t]*,[ \t]*\w+)*)\}\}[ \t]*$", re.MULTILINE)


def fill_doc(**extra: str) -> Callable[[F], F]:
    """Return a decorator replacing ``{{name}}`` lines of a docstring by shared descriptions.

    Parameters
    ----------
    **extra : str
        Descriptions for this function only, or replacing an entry of :data:`PARAMETERS`.

    Returns
    -------
    callable
        The decorator: it fills the placeholders of the function's docstring in place and
        returns the function itself.

    Raises
    ------
    KeyError
        If a placeholder names no known entry (a typo fails at import, not silently).
    """
    entries = {**PARAMETERS, **extra}

    def fill(func: F) -> F:
        def put(match: re.Match) -> str:
            indent, names = match.groups()
            text = "\n".join(entries[name.strip()] for name in names.split(","))
            return "\n".join(indent + line if line else line for line in text.split("\n"))

        if func.__doc__:
            func.__doc__ = _PLACEHOLDER.sub(put, func.__doc__)
        return func

    return fill
