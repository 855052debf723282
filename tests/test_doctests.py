"""The examples in the docstrings of the main entry points run and give what they show."""

import doctest
import importlib

import pytest

MODULES = ["tunnelqp.controller", "tunnelqp.mpc.solver", "tunnelqp.mpc.qp",
           "tunnelqp.mpc.certificate"]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name: str) -> None:
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0, f"{name} has no examples"
    assert result.failed == 0
