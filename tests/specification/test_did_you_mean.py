"""A misspelt spec key (in a spec file or an override) names the field it was probably meant to be."""

from pathlib import Path

import pytest

from shakerdeck.errors import UserError
from shakerdeck.specification.schema import load_spec, with_overrides

TINY = Path(__file__).resolve().parents[2] / "examples" / "tiny.toml"


@pytest.mark.parametrize(
    ("text", "expect"),
    [
        ("[material]\ngama_n = 1e3\n", "unknown key [material] gama_n (did you mean gamma_n?); allowed:"),
        ("[system]\nn_grain = 10\n", "unknown key [system] n_grain (did you mean n_grains?)"),
        ("[sytem]\nn_grains = 10\n", "unknown section [sytem] (did you mean [system]?)"),
    ],
)
def test_spec_file_suggests(tmp_path, text, expect):
    path = tmp_path / "s.toml"
    path.write_text(text)
    with pytest.raises(UserError) as err:
        load_spec(path)
    assert expect in str(err.value)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize(
    ("key", "expect"),
    [
        ("gama_n", "unknown spec field 'gama_n' in override (did you mean gamma_n?)"),
        ("material.gama_n", "unknown spec field 'material.gama_n' in override (did you mean material.gamma_n?)"),
    ],
)
def test_override_suggests(key, expect):
    spec = load_spec(TINY)
    with pytest.raises(UserError) as err:
        with_overrides(spec, {key: 1.0})
    assert str(err.value) == expect


def test_no_suggestion_for_nonsense(tmp_path):
    with pytest.raises(UserError) as err:
        with_overrides(load_spec(TINY), {"frobnicate": 1.0})
    assert "did you mean" not in str(err.value)
