"""The shared docstring filler."""

from __future__ import annotations

import pytest

from nasch._docstrings import PARAMETERS, fill_doc


def test_placeholder_lines_become_indented_entries():
    @fill_doc(extra="extra : int\n    Only here.")
    def f():
        """Summary.

        Parameters
        ----------
        {{vmax}}
        {{extra}}
        """

    assert "{{" not in f.__doc__
    assert "        vmax : int\n            Maximum velocity" in f.__doc__
    assert "        extra : int\n            Only here." in f.__doc__

    @fill_doc()
    def h():
        """Summary.

        Parameters
        ----------
        {{vmax, p_open}}
        """

    assert (
        "        vmax : int\n            Maximum velocity, ``>= 1``.\n"
        "        p : float\n            Braking probability, ``0 < p < 1``.\n"
    ) in h.__doc__


def test_unknown_placeholder_fails_at_decoration():
    with pytest.raises(KeyError):

        @fill_doc()
        def g():
            """{{no_such_parameter}}"""


def test_every_entry_is_a_numpydoc_parameter():
    for name, text in PARAMETERS.items():
        head, *body = text.split("\n")
        # A variant of a parameter's entry is named after it: "p_open" documents "p".
        parameter = head.split(" : ")[0]
        assert name == parameter or name.startswith(parameter + "_")
        assert body and all(b.startswith("    ") for b in body)
