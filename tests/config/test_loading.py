"""Reading a config: YAML 1.2 values, plain data only, ``--set key.path=value`` overrides."""

import math
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from adaptsamp.config import yaml12
from adaptsamp.config.loading import MAX_BYTES, apply_overrides, parse_yaml, read_yaml
from adaptsamp.study import ConfigError, check, expand, load_study, parse_study
from adaptsamp.study.runner import resolve_study
from tests.conftest import small_study


@pytest.fixture
def path(write_config):
    return write_config(small_study(["HT", "RW"], ["MaxMean", "baseline"]))


def test_override_scalars_lists_and_nested_keys(path):
    base = load_study(path)
    study = load_study(
        path,
        [
            "seed=11",
            "sweep.trials=3",
            "sweep.variants=[MaxVar]",
            "field.path_loss_exponent=2",
            "scenarios.RW.opening.samples=4",
            "acquisition.scale=minmax",
        ],
    )
    assert (base.seed, study.seed) == (7, 11)
    assert study.sweep.trials == 3 and [v.title for v in study.sweep.variants] == ["MaxVar"]
    assert study.field.options["path_loss_exponent"] == 2
    assert study.setup("RW").scenario.opening.options == {"samples": 4}
    assert study.acquisition.scale == "minmax"
    assert len(expand(study)) == 2 * 1 * 1 * 3


def test_override_creates_missing_mappings(path):
    study = load_study(path, ["model.refit_every=5"])
    assert study.model.refit_every == 5


def test_overrides_do_not_touch_the_input():
    data = small_study(["HT"], ["MaxMean"])
    apply_overrides(data, ["sweep.trials=9"])
    assert data["sweep"]["trials"] == 1


def test_later_overrides_win(path):
    assert load_study(path, ["seed=1", "seed=2"]).seed == 2


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("seed", "--set 'seed': expected key.path=value"),
        ("=3", "--set '=3': expected key.path=value"),
        ("sweep.trials=[1", "--set 'sweep.trials=[1': the value is not valid YAML"),
        ("seed.x=1", "--set seed.x: 'seed' is not a mapping"),
        ("colour=red", "colour: unknown key"),
        ("sweep.trials=many", "sweep.trials: must be a whole number, got 'many'"),
        ("sweep.trials=0", "sweep.trials: must be > 0, got 0"),
        ("sweep.variants=[]", "sweep.variants: must have at least 1 item, got []"),
        ("seed=1:30", "seed: must be a whole number, got '1:30'"),
        ("a..b=1", "--set 'a..b=1': 'a..b' is not a key path"),
    ],
)
def test_bad_override_names_the_key(path, override, message):
    with pytest.raises(ConfigError) as err:
        load_study(path, [override])
    assert str(err.value).startswith(message), str(err.value)


def test_resolve_takes_objects_mappings_and_paths_alike(path):
    data = small_study(["HT", "RW"], ["MaxMean", "baseline"])
    from_path = resolve_study(path, ["seed=3"])
    from_dict = resolve_study(data, ["seed=3"])
    from_object = resolve_study(parse_study(data), ["seed=3"])
    assert from_path == from_dict == from_object
    assert resolve_study(from_object) is from_object


def test_an_option_that_only_fails_when_built_is_caught_before_any_run(path):
    # Each option is valid alone; together measuring would cost nothing.
    change = "scenarios.HT.team={cost: energy, capacity_j: 100}"
    with pytest.raises(ConfigError, match=r"^scenarios\.HT\.team\.cost: energy: a measurement"):
        check(expand(load_study(path, [change])))


# The YAML reader: YAML 1.2 scalars, and plain data only ------------------------------
@pytest.mark.parametrize(
    ("text", "value"),
    [
        ("1e-6", 1e-6),  # YAML 1.1 (PyYAML) reads this as a string
        ("1.5E+3", 1500.0),
        (".5", 0.5),
        ("-.inf", float("-inf")),
        ("0o17", 15),
        ("0x1F", 31),
        ("017", 17),  # YAML 1.1: octal 15
        ("true", True),
        ("False", False),
        ("yes", "yes"),  # YAML 1.1: True
        ("no", "no"),
        ("on", "on"),
        ("off", "off"),
        ("y", "y"),
        ("1:30", "1:30"),  # YAML 1.1: sexagesimal 90
        ("1_000", "1_000"),  # YAML 1.1: 1000
        ("2024-01-01", "2024-01-01"),  # YAML 1.1: a date
        ("~", None),
        ("null", None),
        ("", None),
        ("'3'", "3"),
    ],
)
def test_scalars_are_read_as_yaml_1_2(text, value):
    assert parse_yaml(f"a: {text}", "x.yaml") == {"a": value}


def test_nan_is_read_as_a_float():
    assert math.isnan(parse_yaml("a: .nan", "x.yaml")["a"])


def test_merge_keys_of_yaml_1_1_are_plain_keys():
    # '<<' merges only in YAML 1.1; here it is an (unknown) key of the study.
    assert parse_yaml("<<: {seed: 1}", "x.yaml") == {"<<": {"seed": 1}}


BOMB = "a: &a [1, 1, 1, 1, 1, 1, 1, 1, 1, 1]\n" + "".join(
    f"{n}: &{n} [{', '.join([f'*{p}'] * 10)}]\n"
    for p, n in zip("abcdefgh", "bcdefghi", strict=True)
)

REFUSED = {
    "duplicate key": (
        "sweep: {scenarios: [HT], scenarios: [RW]}",
        "line 1, column 26: duplicate key 'scenarios' (first at line 1)",
    ),
    "duplicate key on two lines": (
        "seed: 1\nname: x\nseed: 2\n",
        "line 3, column 1: duplicate key 'seed' (first at line 1)",
    ),
    "set tag": ("sweep: !!set {HT}", "line 1, column 8: tag !!set is not allowed"),
    "python tag": (
        "seed: !!python/object/apply:os.getpid []",
        "tag !!python/object/apply:os.getpid is not allowed",
    ),
    "local tag": ("seed: !three 3", "tag !three is not allowed"),
    "recursive alias": ("name: &a [*a]", "line 1, column 11: alias *a refers to itself"),
    "recursive mapping": ("a: &a {b: *a}", "alias *a refers to itself"),
    "undefined alias": ("name: *nowhere", "alias *nowhere is not defined"),
    "alias bomb": (
        BOMB,
        "line 5, column 36: holds more than 100,000 values once its aliases are expanded",
    ),
    "deep nesting": (
        "a: " + "[" * 5000 + "]" * 5000,
        "line 1, column 67: nested deeper than 64 levels",
    ),
    "NUL": ("name: a\x00b", "line 1, column 8: control character U+0000 is not allowed"),
    "escape": (
        "seed: 1\nname: \x1b[31mred",
        "line 2, column 7: control character U+001B is not allowed",
    ),
    "escaped NUL": ('name: "a\\0b"', "line 1, column 7: control character U+0000 is not allowed"),
    "DEL": ("name: \x7f", "control character U+007F is not allowed"),
    "number key": ("1: x", "line 1, column 1: key 1 is not a name; quote it to use it as one"),
    "null key": ("~: x", "key null is not a name"),
    "list key": ("? [a]\n: x", "key ['a'] is not a name"),
    "huge integer": (
        "seed: 1" + "0" * 5000,
        "line 1, column 7: the number 10000000000000000000... is too long",
    ),
    "syntax": (
        "sweep:\n  scenarios: [HT\n  variants: x\n",
        "YAML syntax error at line 3, column 11",
    ),
    "two documents": (
        "seed: 1\n---\nseed: 2\n",
        "expected a single document in the stream, but found another document",
    ),
}


@pytest.mark.parametrize("case", sorted(REFUSED))
def test_what_plain_config_data_never_holds_is_refused_with_its_place(case, tmp_path):
    text, message = REFUSED[case]
    path = tmp_path / "study.yaml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ConfigError) as err:
        read_yaml(path)
    assert str(err.value).startswith(f"{path}: "), str(err.value)
    assert message in str(err.value)
    assert len(str(err.value).splitlines()) == 1


def test_an_alias_bomb_is_refused_before_it_is_expanded(tmp_path):
    # Ten levels of ten: 10**10 values if expanded; refused from the event stream.
    text = BOMB + "j: &j [" + ", ".join(["*i"] * 10) + "]\n"
    path = tmp_path / "bomb.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError, match="holds more than 100,000 values"):
        read_yaml(path)


def test_text_that_is_not_utf8_is_refused_with_its_place(tmp_path):
    path = tmp_path / "latin1.yaml"
    path.write_bytes("seed: 1\nname: café\n".encode("latin-1"))
    with pytest.raises(ConfigError) as err:
        read_yaml(path)
    assert str(err.value) == f"{path}: line 2, column 10: not UTF-8 text (byte 0xe9)"


def test_binary_bytes_are_refused(tmp_path):
    path = tmp_path / "random.yaml"
    path.write_bytes(bytes(range(256)) * 4)
    with pytest.raises(ConfigError) as err:
        read_yaml(path)
    assert str(err.value) == f"{path}: line 2, column 118: not UTF-8 text (byte 0x80)"


def test_a_utf8_byte_order_mark_is_accepted(tmp_path):
    path = tmp_path / "bom.yaml"
    path.write_bytes("\ufeffseed: 3\n".encode())
    assert read_yaml(path) == {"seed": 3}


def test_a_file_too_large_is_refused_without_reading_it_all(tmp_path):
    path = tmp_path / "big.yaml"
    path.write_text("# padding\n" * (MAX_BYTES // 10 + 1))
    with pytest.raises(ConfigError, match=r"big\.yaml: larger than 1024 KiB"):
        read_yaml(path)


@pytest.mark.parametrize(
    ("text", "kind"),
    [
        ("- seed\n- 1\n", "a list"),
        ("study\n", "a string"),
        ("3\n", "a single value"),
        ("", "an empty file"),
    ],
)
def test_the_top_level_must_be_a_mapping(text, kind, tmp_path):
    path = tmp_path / "study.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError) as err:
        read_yaml(path)
    assert str(err.value) == f"{path}: a study config must be a mapping of keys, not {kind}"


def test_a_directory_is_not_a_config(tmp_path):
    with pytest.raises(ConfigError, match="not a regular file"):
        read_yaml(tmp_path)


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("name=!!python/name:os.system", "tag !!python/name:os.system is not allowed"),
        ("name=&a [*a]", "alias *a refers to itself"),
        ("seed=\x00", "control character U+0000 is not allowed"),
        ("sweep={scenarios: [HT], scenarios: [RW]}", "duplicate key 'scenarios'"),
    ],
)
def test_set_values_go_through_the_same_reader(path, override, message):
    with pytest.raises(ConfigError) as err:
        load_study(path, [override])
    text = str(err.value)
    assert text.startswith(f"--set {override!r}: the value is not valid YAML (") and message in text


def test_set_values_are_yaml_1_2_too(path):
    study = load_study(path, ["field.noise_variance=1e-6", "name=yes"])
    assert study.field.options["noise_variance"] == 1e-6 and study.name == "yes"


# One parse, on libyaml's parser where PyYAML has it ------------------------------------
@pytest.fixture
def pure_only(monkeypatch):
    """The loader as it reads where PyYAML has no libyaml."""
    monkeypatch.setattr(yaml12, "_CParser", None)


def _read(text: str) -> tuple[str, Any]:
    """What the loader makes of ``text``: its data, or its one-line message."""
    try:
        return "data", parse_yaml(text, "x.yaml")
    except ConfigError as err:
        return "error", str(err)


def _same(a: Any, b: Any) -> bool:
    """Equal, NaN equal to NaN."""
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a):
        return math.isnan(b)
    if isinstance(a, dict) and isinstance(b, dict):
        return list(a) == list(b) and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    return type(a) is type(b) and a == b


def test_pyyaml_here_has_libyaml():
    # Otherwise the tests below compare the pure parser with itself.
    assert yaml12._CParser is not None


def test_a_config_is_parsed_once_by_libyaml(monkeypatch, tmp_path):
    made = []

    def counted(parser):
        def make(text):
            made.append(parser.__name__)
            return parser(text)

        return make

    monkeypatch.setattr(yaml12, "_CParser", counted(yaml12._CParser))
    monkeypatch.setattr(yaml12, "_PureParser", counted(yaml12._PureParser))
    path = tmp_path / "study.yaml"
    path.write_text((Path(__file__).parents[2] / "configs" / "paper.yaml").read_text())
    assert read_yaml(path)["sweep"]["trials"] == 5
    assert made == ["CParser"]
    # A text libyaml refuses is read again by the pure parser, for its message.
    with pytest.raises(ConfigError, match="found character '@' that cannot start any token"):
        parse_yaml("seed: @1", "x.yaml")
    assert made == ["CParser", "CParser", "_PureParser"]


@pytest.mark.parametrize("case", sorted(REFUSED))
def test_without_libyaml_the_same_texts_are_refused_alike(case, pure_only):
    text, message = REFUSED[case]
    kind, said = _read(text)
    assert kind == "error" and message in said, said


@pytest.mark.parametrize("text", ["a: 1e-6", "a: 0x1F", "a: yes", "a: ~", "a: 'x'", "<<: {b: 1}"])
def test_without_libyaml_scalars_are_read_alike(text, monkeypatch):
    with_libyaml = _read(text)
    monkeypatch.setattr(yaml12, "_CParser", None)
    assert _same(_read(text), with_libyaml)


SCALARS = st.one_of(
    st.none(), st.booleans(), st.integers(), st.floats(),
    st.text(st.characters(codec="utf-8", exclude_categories=("Cs",)), max_size=12),
    st.sampled_from(["1e-6", "yes", "0o17", "1:30", "~", "", " x ", "a: b", "- c", "#", "é"]),
)  # fmt: skip
DATA = st.recursive(
    SCALARS,
    lambda inner: st.one_of(
        st.lists(inner, max_size=4), st.dictionaries(st.text(max_size=6), inner, max_size=4)
    ),
    max_leaves=20,
)


@st.composite
def yaml_texts(draw: st.DrawFn) -> str:
    """YAML as PyYAML writes it (block or flow), then perhaps cut, spliced or retyped."""
    data = {"a": draw(DATA), "seed": 1}
    text = yaml.safe_dump(data, default_flow_style=draw(st.sampled_from([False, True, None])))
    anchors = draw(st.sampled_from(["", "x: &k [1, 2]\ny: *k\n", "x: &k {u: 1}\ny: [*k, *k]\n"]))
    text += anchors
    edit = draw(st.sampled_from(["none", "cut", "insert", "replace"]))
    if edit != "none" and text:
        at = draw(st.integers(0, len(text) - 1))
        chars = draw(st.text(st.sampled_from(list("[]{}:,-?&*!|>'\"#%@` \t\n\\xé")), max_size=3))
        if edit == "cut":
            text = text[:at] + text[at + draw(st.integers(1, 5)) :]
        elif edit == "insert":
            text = text[:at] + chars + text[at:]
        else:
            text = text[:at] + chars + text[at + len(chars) :]
    return text


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(yaml_texts())
def test_libyaml_and_the_pure_parser_read_every_text_alike(text):
    with_libyaml = _read(text)
    saved = yaml12._CParser
    yaml12._CParser = None  # no fixture: hypothesis runs this body many times
    try:
        pure = _read(text)
    finally:
        yaml12._CParser = saved
    # The same data, or both refuse the text. libyaml reads some YAML the pure parser
    # does not (a tab before a ':', ...), and then the data or a later problem: a
    # matter of syntax only, never a text the loader's own rules refuse.
    if with_libyaml[0] == "data" and pure[0] == "error":
        assert pure[1].startswith("x.yaml: YAML syntax error at "), (with_libyaml, pure)
        assert not any(m in pure[1] for m in ("duplicate", "single document")), pure
    elif with_libyaml[0] == "data":
        assert _same(with_libyaml, pure), (with_libyaml, pure)
    else:
        assert pure[0] == "error", (with_libyaml, pure)
