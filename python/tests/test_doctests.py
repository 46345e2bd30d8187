"""The examples in the docstrings (help(sparky.forward) is the manual) run."""

from __future__ import annotations

import doctest

import pytest

import sparky
import sparky._api
import sparky._params
import sparky.can


@pytest.mark.parametrize("module", [sparky._api, sparky._params, sparky.can])
def test_docstring_examples(module: object) -> None:
    result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)  # type: ignore[arg-type]
    assert result.attempted > 0 and result.failed == 0
