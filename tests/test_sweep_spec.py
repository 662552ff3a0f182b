"""Tests of sweep.spec: a spec's rows, seeds and every bad key named before any run."""

import pytest

from sweep.spec import EXPERIMENTS, SpecError, load_spec, parse_spec


def _spec(**over):
    data = {
        "sweep": {"name": "t", "experiment": "identify", "seed": 7, "figures": ["T3_s"]},
        "settings": {"joint": "elbow", "samples": 128},
        "axes": {"level": [0.5, 1.0], "friction": [0.5, 1.0, 2.0]},
    }
    for table, value in over.items():
        data[table] = value
    return data


def test_rows_are_the_product_of_the_axes_times_the_repeats():
    spec = parse_spec(_spec(sweep={"experiment": "identify", "repeats": 2}))
    rows = spec.rows()
    assert spec.n_runs == len(rows) == 2 * 3 * 2
    assert [r.index for r in rows] == list(range(12))
    combos = {(r.param("level"), r.param("friction")) for r in rows}
    assert combos == {(a, b) for a in (0.5, 1.0) for b in (0.5, 1.0, 2.0)}
    assert all(r.param("joint") == "elbow" and r.param("samples") == 128 for r in rows)
    assert len({r.key for r in rows}) == len({r.seed for r in rows}) == 12


def test_same_spec_same_rows_and_another_seed_other_draws():
    axes = {"rotation": {"random": "integers", "low": 0, "high": 4094, "n": 5}}
    a = parse_spec(_spec(axes=axes)).rows()
    b = parse_spec(_spec(axes=axes)).rows()
    assert a == b
    other = parse_spec(_spec(axes=axes, sweep={"experiment": "identify", "seed": 8})).rows()
    assert [r.param("rotation") for r in other] != [r.param("rotation") for r in a]
    assert all(0 <= r.param("rotation") <= 4094 for r in a)


def test_uniform_draws_stay_in_their_bounds():
    axes = {"friction": {"random": "uniform", "low": 0.5, "high": 2.0, "n": 50}}
    values = [r.param("friction") for r in parse_spec(_spec(axes=axes)).rows()]
    assert len(values) == 50 and min(values) >= 0.5 and max(values) <= 2.0


@pytest.mark.parametrize(
    ("over", "named"),
    [
        ({"axes": {"levle": [0.5]}}, "unknown key axes.levle"),
        ({"axes": {"level": [0.5, 25.0]}}, "axes.level must be in"),
        ({"axes": {"friction": [0.0]}}, "friction must be in"),
        ({"axes": {"rotation": [1.5]}}, "rotation must be an integer"),
        ({"axes": {"level": [0.5, 0.5]}}, "axes.level lists a value twice"),
        ({"settings": {"joint": "wrist"}}, "joint must be one of"),
        ({"sweep": {"experiment": "dance"}}, "sweep.experiment"),
        ({"sweep": {"experiment": "identify", "figures": ["T5"]}}, "unknown figure 'T5'"),
        ({"sweep": {"experiment": "identify", "sede": 1}}, "sweep.sede"),
        ({"sweep": {"experiment": "replay"}, "axes": {}, "settings": {}}, "settings.job"),
        ({"axes": {"joint": ["body"]}, "settings": {"joint": "body"}}, "both a setting"),
    ],
)
def test_bad_spec_is_one_error_naming_the_key(over, named):
    with pytest.raises(SpecError, match=named.replace("(", r"\(")):
        parse_spec(_spec(**over))


def test_every_experiment_accepts_the_plant_keys():
    for name in EXPERIMENTS:
        if name == "replay":
            continue
        spec = parse_spec(
            {"sweep": {"experiment": name}, "axes": {"link_mass": [0.5, 2.0], "armature": [1.0]}}
        )
        assert spec.n_runs == 2


def test_load_spec_reads_toml_and_rejects_other_text(tmp_path):
    good = tmp_path / "a.toml"
    good.write_text('[sweep]\nexperiment = "step"\n[axes]\nvolts = [1.0, 2.0]\n')
    assert load_spec(good).n_runs == 2
    bad = tmp_path / "b.toml"
    bad.write_text("[sweep\n")
    with pytest.raises(SpecError, match="not a TOML file"):
        load_spec(bad)


def test_runs_are_counted_before_any_draw_and_held_to_max_runs():
    axes = {
        "friction": {"random": "uniform", "low": 0.5, "high": 2.0, "n": 10},
        "level": [0.5, 1.0],
    }
    spec = parse_spec(_spec(axes=axes), max_runs=20)
    assert spec.n_runs == 20
    with pytest.raises(
        SpecError, match=r"the sweep has 20 runs \(axes 10 x 2, repeats 1\); --max-runs allows 19"
    ):
        parse_spec(_spec(axes=axes), max_runs=19)
    huge = {
        k: {"random": "uniform", "low": 0.5, "high": 2.0, "n": 10_000}
        for k in ("friction", "armature")
    }
    with pytest.raises(SpecError, match="has 100000000 runs"):
        parse_spec(_spec(axes=huge))  # refused at once: no 10^8 rows made


@pytest.mark.parametrize(
    ("name", "ok"),
    [
        ("t3t4-level_1.0", True),
        ("x/../../escaped", False),
        ("..", False),
        ("a..b", False),
        ("", False),
        (".hidden", False),
        ("x" * 101, False),
        (5, False),
    ],
)
def test_a_sweep_name_is_one_plain_name(name, ok):
    data = _spec(sweep={"experiment": "identify", "name": name})
    if ok:
        assert parse_spec(data).name == name
    else:
        with pytest.raises(SpecError, match="sweep.name must be a plain name"):
            parse_spec(data)


def test_a_random_axis_of_a_named_key_is_refused():
    axes = {"joint": {"random": "integers", "low": 0, "high": 2, "n": 2}}
    with pytest.raises(SpecError, match="axes.joint takes names"):
        parse_spec(_spec(axes=axes, settings={"samples": 128}))
