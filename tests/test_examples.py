"""Examples are scripts; they run here so the README cannot drift from the code."""

from __future__ import annotations

import runpy

import pytest

from conftest import ROOT


@pytest.mark.parametrize("path", sorted((ROOT / "examples").glob("*.py")), ids=lambda p: p.name)
def test_example_runs(path, capsys):
    runpy.run_path(str(path), run_name="__main__")
    assert capsys.readouterr().out
