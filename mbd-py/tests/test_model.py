"""mbd.load / mbd.loads, overrides, Model.check, located errors, pickling."""

import pickle

import pytest

import mbd
from conftest import example_model, test_model

PENDULUM = example_model("pendulum.ron")
SPRING_MASS = example_model("spring_mass.ron")


def test_load_reads_the_file_and_its_solver_settings():
    m = mbd.load(PENDULUM)
    assert m.name == str(PENDULUM)
    assert m.bodies == ["rod"]
    assert m.end_time == 2.0
    assert m.output_step == 0.01
    assert m.rtol == 1e-8
    assert m.overrides == []
    assert "Revolute" in m.source


def test_loads_compiles_text_under_a_name():
    text = PENDULUM.read_text()
    m = mbd.loads(text, name="my_pendulum.ron")
    assert m.name == "my_pendulum.ron"
    assert m.bodies == ["rod"]
    assert mbd.loads(text).name == "<string>"


@pytest.mark.parametrize(
    "set_",
    [
        {"solver.rtol": 1e-6, "bodies[rod].mass": 2.4},
        ["solver.rtol=1e-6", "bodies[rod].mass=2.4"],
        [("solver.rtol", 1e-6), ("bodies[rod].mass", 2.4)],
    ],
)
def test_overrides_as_dict_strings_or_pairs(set_):
    m = mbd.load(PENDULUM, set=set_)
    assert m.rtol == 1e-6
    assert sorted(m.overrides) == ["bodies[rod].mass=2.4", "solver.rtol=0.000001"]
    assert m.check()["bodies"][0]["mass"] == 2.4


def test_one_override_string_and_with_set():
    m = mbd.load(PENDULUM, set="solver.end_time=0.5")
    assert m.end_time == 0.5
    m2 = m.with_set({"solver.output_step": 0.05})
    assert (m2.end_time, m2.output_step) == (0.5, 0.05)
    assert m.output_step == 0.01  # the original is unchanged
    with pytest.raises(mbd.ModelError):
        m.with_set({"solver.end_time": 1.0})  # the same value named twice


def test_a_path_that_names_nothing_is_a_located_model_error():
    with pytest.raises(mbd.ModelError) as info:
        mbd.load(PENDULUM, set={"bodies[rodd].mass": 2.0})
    e = info.value
    assert str(e).startswith(f"{PENDULUM}:")
    assert e.file == str(PENDULUM)
    assert e.line is not None and e.column is not None
    assert f"{PENDULUM}:{e.line}:{e.column}:" in str(e)
    assert e.kind == "Override"
    assert "rod" in str(e)  # the names it could have meant


@pytest.mark.parametrize(
    "set_, words",
    [
        ({"bodies[rod].mass": "heavy"}, "not a number"),
        ({"bodies[rod].mass": float("nan")}, "finite"),
        (["bodies[rod].mass"], "PATH=VALUE"),
        (["bodies[rod.mass=1"], "`]`"),
        (42, "set= takes"),
    ],
)
def test_bad_override_arguments_raise_model_error(set_, words):
    with pytest.raises(mbd.ModelError, match=words.replace("[", r"\[")) as info:
        mbd.load(PENDULUM, set=set_)
    assert info.value.line is None and info.value.kind == "Argument"


def test_a_negative_mass_by_override_is_refused_like_one_in_the_file():
    with pytest.raises(mbd.ModelError) as info:
        mbd.load(PENDULUM, set={"bodies[rod].mass": -1.0})
    assert info.value.kind == "InvalidValue"
    assert info.value.line is not None
    assert "mass" in str(info.value)


def test_a_bad_model_file_raises_with_file_line_and_column():
    path = test_model("malformed/unknown_marker.ron")
    with pytest.raises(mbd.ModelError) as info:
        mbd.load(path)
    e = info.value
    assert str(e).startswith(f"{path}:19:55: joint \"pivot\" refers to unknown marker \"rod.pivt\"")
    assert (e.file, e.line, e.column) == (str(path), 19, 55)
    assert e.path == "joints[0].j"
    assert e.kind == "UnknownMarker"
    assert e.help == 'did you mean "rod.pivot"?'
    assert 'did you mean "rod.pivot"?' in str(e)
    # The report shows the offending line with the text marked, as `mbd check` does.
    assert 'Revolute(name: "pivot", i: "ground.pivot", j: "rod.pivt")' in e.report
    assert "not defined" in e.report
    assert isinstance(e, mbd.MbdError)


def test_a_syntax_error_in_a_string_is_located_in_it():
    text = '(\n    format: 1,\n    bodies: [(name: "a", mass: )],\n)\n'
    with pytest.raises(mbd.ModelError) as info:
        mbd.loads(text, name="broken.ron")
    e = info.value
    assert e.kind == "Syntax"
    assert (e.file, e.line) == ("broken.ron", 3)
    assert str(e).startswith(f"broken.ron:3:{e.column}:")


def test_a_missing_file_is_a_model_error_naming_it():
    with pytest.raises(mbd.ModelError, match="cannot read the model file") as info:
        mbd.load("no/such/model.ron")
    assert info.value.kind == "Io"


def test_check_reports_what_mbd_check_prints():
    r = mbd.load(example_model("slider_crank.ron")).check()
    assert r["consistent"] is True and r["error"] is None
    assert r["redundant_equations"] == []
    assert r["dof"] == 1
    assert r["assembly_residual"] < 1e-8
    assert r["text"].startswith(f"model {example_model('slider_crank.ron')}\nbodies: 3\n")
    assert "initial conditions: consistent" in r["text"]
    kinds = {c["name"]: c["kind"] for c in r["constraints"]}
    assert "revolute" in kinds.values()


def test_check_names_redundant_equations_without_raising():
    r = mbd.load(test_model("models/four_bar_revolutes.ron")).check()
    assert r["consistent"] is False
    assert r["gruebler_dof"] == -3
    assert r["redundant_equations"] == [
        '"d" (equation 3)',
        '"d" (equation 4)',
        '"d" (equation 5)',
    ]
    assert "InLine" in r["help"]
    assert "Grübler count 6 × 3 − 21 = -3" in r["text"]
    assert "initial conditions: FAILED" in r["text"]


def test_check_of_an_unassemblable_model_says_why():
    r = mbd.load(test_model("models/unassemblable.ron")).check()
    assert r["consistent"] is False
    assert "cannot be assembled at t = 0 s" in r["error"]


def test_a_model_pickles_as_its_text_and_overrides():
    m = mbd.load(SPRING_MASS, set={"bodies[mass].mass": 3.2})
    back = pickle.loads(pickle.dumps(m))
    assert (back.name, back.source, back.overrides) == (m.name, m.source, m.overrides)
    assert back.check()["bodies"][0]["mass"] == 3.2
