"""``adaptsamp list``: every component by kind, with its package and options."""

from adaptsamp.cli import main
from adaptsamp.cli.components import kinds, render


def test_lists_every_kind_with_options(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    for kind in kinds():
        assert f"{kind}s (entry-point group adaptsamp.{kind}s):" in out
    assert "  wifi  (adaptsamp)" in out
    assert "      noise_variance: number > 0 <= 10000, default 0.65. Measurement noise" in out
    assert "      capacity_j: number > 0 <= 1e+10, required." in out


def test_one_kind_and_an_unknown_kind(capsys):
    assert main(["list", "opening"]) == 0
    out = capsys.readouterr().out
    assert "random_walk" in out and "wifi" not in out
    assert main(["list", "widget"]) == 2
    assert "unknown kind 'widget'; known: field, variant" in capsys.readouterr().err


def test_render_says_an_option_in_a_few_words():
    assert render({"type": "number", "exclusiveMinimum": 0}) == "number > 0"
    assert render({"enum": ["e", "10"]}) == "'e' | '10'"
    point = {"type": "array", "prefixItems": [{"type": "number"}, {"type": "number"}]}
    assert render(point) == "[number, number]"
    assert render({"anyOf": [{"type": "integer", "minimum": 2}, {"type": "null"}]}) == (
        "whole number >= 2 | none"
    )
