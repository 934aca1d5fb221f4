"""Sweep expansion (lga.sweeps.spec) and the two doors: `lga run` and the workflow's sweep files.

The workflow checks a sweep file with lga.sweeps.spec.expand (the schema, its scene part generated from
lga.model.scenes, then lga.model.scenes.resolve for every point); `lga run` checks its options with
lga.model.scenes.resolve and RunOptions.check. The door tests feed the same values to both and require
the same verdict; the command line gets each value as the workflow writes it (format_value).
"""

import copy
import dataclasses
import json
from pathlib import Path

import pytest

import lga.sim
from lga import cli
from lga.errors import SweepError
from lga.model.scenes import SCENES, Param
from lga.sweeps.jobs import (
    JOB_SECONDS,
    MIN_JOBS,
    chunk_slices,
    chunks,
    point_seconds,
    points_per_job,
)
from lga.sweeps.points import (
    OUTPUT_FILES,
    OUTPUT_FLAGS,
    SINGLE_POINT,
    expand_points,
    format_value,
    point_name,
    seed_range,
)
from lga.sweeps.spec import (
    FAST_AXIS,
    expand,
    load_sweeps,
    main,
    merge,
    read_schema,
    read_yaml,
    sweep_schema,
    validate,
)

from .helpers import TINY_JAM

ROOT = Path(__file__).resolve().parents[1]
BASE_SCHEMA = ROOT / "workflow" / "schemas" / "sweep.schema.yaml"
SCHEMA = read_schema(BASE_SCHEMA)


# ---------------------------------------------------------------------------- points
@pytest.mark.parametrize(
    ("value", "text"),
    [
        (0.1, "0.1"),
        (0.10, "0.1"),
        (1, "1"),
        (1.0, "1"),
        (-0.0, "0"),
        (0.30000000000000004, "0.3"),
        (1e-7, "1e-07"),
        (200, "200"),
        (True, "true"),
        (False, "false"),
        ("narrow", "narrow"),
    ],
)
def test_format_value(value, text):
    assert format_value(value) == text


def test_format_value_numpy():
    np = pytest.importorskip("numpy")
    assert format_value(np.float64(0.10)) == "0.1"
    assert format_value(np.int64(4)) == "4"
    assert format_value(np.bool_(True)) == "true"
    assert format_value(np.round(np.arange(0.15, 0.3, 0.01), 2)[5]) == "0.2"


def test_point_name_sorts_keys():
    assert point_name({"outlet_width": 4, "density": 0.05}) == "density=0.05_outlet_width=4"
    assert point_name({}) == SINGLE_POINT == "base"


def test_expand_points_product_in_value_order():
    points = expand_points({"outlet_width": [6, 4], "density": [0.10, 0.05]})
    assert list(points) == [
        "density=0.1_outlet_width=6",
        "density=0.1_outlet_width=4",
        "density=0.05_outlet_width=6",
        "density=0.05_outlet_width=4",
    ]
    assert points["density=0.05_outlet_width=4"] == {"density": "0.05", "outlet_width": "4"}
    assert expand_points({}) == {"base": {}}
    # expand_points builds the names itself (once per axis value): they are point_name's
    mixed = expand_points({"outlet_width": [6, 4], "density": [0.10, 0.05], "g": [1e-05, 0.2]})
    assert all(point_name(values) == name for name, values in mixed.items())


def test_expand_points_same_text_twice():
    with pytest.raises(SweepError, match="same point 'density=0.1'"):
        expand_points({"density": [0.1, 0.1000000000001]})


def test_seed_range():
    assert seed_range(1) == "0"
    assert seed_range(30) == "0-29"


def test_merge():
    base = {"steps": 5000, "set": {"H": 200, "g": 0.2}, "axes": {"density": [0.1, 0.2]}}
    override = {"steps": 1500, "set": {"g": 0.1, "mu": 0.0}, "axes": {"density": [0.3]}}
    merged = merge(base, override)
    assert merged == {
        "steps": 1500,
        "set": {"H": 200, "g": 0.1, "mu": 0.0},
        "axes": {"density": [0.3]},
    }
    assert list(merged["set"]) == ["H", "g", "mu"]  # file order kept: same --set order
    assert base["set"] == {"H": 200, "g": 0.2}  # inputs unchanged
    assert merge(base, {"axes": None, "set": {"g": None}}) == {"steps": 5000, "set": {"H": 200}}


# ---------------------------------------------------------------------------- the schema
KIND_TYPES = {int: "integer", float: "number", bool: "boolean", str: "string"}


def test_schema_file_defines_no_scene_part():
    """Scene names, parameters, types and ranges are only in lga/model/scenes.py."""
    base = read_yaml(BASE_SCHEMA)
    assert "$defs" not in base and "allOf" not in base
    assert "enum" not in base["properties"]["scene"]
    assert "items" not in base["properties"]["outputs"]
    for key in ("set", "axes"):
        assert set(base["properties"][key]) <= {"type", "default", "description"}
    text = BASE_SCHEMA.read_text()
    for scene in SCENES.values():
        for param in scene.params:
            assert f"{param.name}:" not in text, param.name


@pytest.mark.parametrize("scene", list(SCENES))
def test_schema_equals_parameter_table(scene):
    params = SCENES[scene].params
    defs = SCHEMA["$defs"]
    names = [param.name for param in params]
    assert defs[f"{scene}_set"]["propertyNames"]["enum"] == names
    assert defs[f"{scene}_axes"]["propertyNames"]["enum"] == names
    for param in params:
        fragment = defs[f"{scene}_set"]["properties"][param.name]
        assert fragment["type"] == KIND_TYPES[param.kind]
        assert fragment.get("minimum") == param.low
        assert fragment.get("maximum") == param.high
        assert fragment.get("enum", []) == list(param.choices)
        assert "default" not in fragment  # defaults are the scene's, filled in by resolve
        axis = defs[f"{scene}_axes"]["properties"][param.name]
        assert axis == {"type": "array", "minItems": 1, "items": fragment}
    assert SCHEMA["properties"]["scene"]["enum"] == list(SCENES)
    assert SCHEMA["properties"]["outputs"]["items"]["enum"] == list(OUTPUT_FILES)


def test_new_parameter_needs_no_schema_edit(monkeypatch):
    box = SCENES["box"]
    extra = Param("stickiness", float, 0.0, 0, 0.5, help="a new parameter")
    monkeypatch.setitem(SCENES, "box", dataclasses.replace(box, params=(*box.params, extra)))
    schema = read_schema(BASE_SCHEMA)
    sweep = {"scene": "box", "set": {"stickiness": 0.25}, "axes": {"stickiness": []}}
    with pytest.raises(SweepError, match="axes/stickiness"):
        expand(sweep, schema, name="box_new")
    del sweep["axes"]
    assert expand(sweep, schema, name="box_new").fixed == {"stickiness": "0.25"}
    with pytest.raises(SweepError, match="set/stickiness.*maximum"):
        expand({**sweep, "set": {"stickiness": 0.75}}, schema, name="box_new")


def test_schema_main_prints_the_whole_schema(capsys):
    assert main([str(BASE_SCHEMA)]) == 0
    assert json.loads(capsys.readouterr().out) == json.loads(json.dumps(SCHEMA))


def test_sweep_schema_does_not_change_its_argument():
    base = read_yaml(BASE_SCHEMA)
    copy = json.loads(json.dumps(base))
    sweep_schema(base)
    assert base == copy


# ---------------------------------------------------------------------------- expand
def test_expand_tiny_sweep():
    sweep = expand(TINY_JAM, SCHEMA, name="tiny_jam", file="tiny_jam.yaml")
    assert sweep.name == "tiny_jam" and sweep.scene == "jam" and sweep.file == "tiny_jam.yaml"
    assert list(sweep.points) == ["density=0.1", "density=0.4"]
    assert sweep.fixed == {
        "g": "0.2",
        "p": "0.1",
        "mu": "0.02",
        "friction": "true",
        "H": "60",
        "W": "20",
    }
    assert sweep.params("density=0.4") == {**sweep.fixed, "density": "0.4"}
    # schema defaults
    assert (sweep.record_every, sweep.quiet_steps, sweep.precision_bits) == (1, 500, 16)
    assert sweep.resources == {} and sweep.description == ""
    assert TINY_JAM["set"]["g"] == 0.2 and "record_every" not in TINY_JAM  # input unchanged


def test_expand_run_options_are_ints():
    """`steps: 300.0` passes the schema (an integer); lga run gets `--steps 300`."""
    sweep = expand({**TINY_JAM, "steps": 300.0, "seeds": 2.0}, SCHEMA, name="tiny")
    assert (type(sweep.steps), sweep.steps, sweep.seeds) == (int, 300, 2)


@pytest.mark.parametrize(
    ("change", "names"),
    [
        ({"colour": "red"}, ["colour"]),
        ({"set": {**TINY_JAM["set"], "g": 1.2}}, ["set/g", "1.2"]),
        ({"set": {**TINY_JAM["set"], "H": 100_001}}, ["set/H", "100001", "maximum"]),
        ({"axes": {"density": []}}, ["axes/density"]),
        ({"axes": {"density": [0.1, 0.10]}}, ["axes/density", "same value"]),
        ({"scene": "silo"}, ["scene", "silo"]),
        ({"set": {**TINY_JAM["set"], "fill_h": 5}}, ["set", "fill_h"]),
        ({"set": {**TINY_JAM["set"], "density": 0.2}}, ["axes/density", "set"]),
        ({"set": {**TINY_JAM["set"], "outlet_width": 19}}, ["outlet_width=19", "[1, 18]"]),
        ({"outputs": ["pictures"]}, ["outputs/0", "pictures"]),
        ({"name": "2fast"}, ["name"]),
    ],
)
def test_expand_names_the_key(change, names):
    with pytest.raises(SweepError) as err:
        expand({**TINY_JAM, **change}, SCHEMA, name="bad", where="sweep file bad.yaml")
    message = str(err.value)
    assert message.startswith("sweep file bad.yaml: ")
    for name in names:
        assert name in message


def test_expand_needs_a_mapping():
    with pytest.raises(SweepError, match="expected a mapping"):
        expand(["scene", "jam"], SCHEMA, name="bad")


# ---------------------------------------------------------------------------- chunks
BIG = {**TINY_JAM, "steps": 300, "seeds": 1, "set": {"g": 0.2, "mu": 0.02}, "outputs": ["summary"],
       "axes": {"density": [round(0.05 * k, 2) for k in range(1, 21)], "p": [0.1, 0.2]}}  # fmt: skip


def test_points_per_job_auto_and_explicit():
    small = expand(TINY_JAM, SCHEMA, name="tiny")  # 2 points: one job each (>= MIN_JOBS jobs)
    assert small.job_points == "auto" and points_per_job(small) == 1
    big = expand(BIG, SCHEMA, name="big")  # 40 short points: MIN_JOBS jobs
    assert big.cells == 200 * 20
    assert points_per_job(big) == 10 and len(chunks(big)) == MIN_JOBS
    axes = {**BIG["axes"], "p": [0.1, 0.2, 0.3, 0.4]}  # 80 points of 0.6 s each
    long = expand({**BIG, "steps": 5000, "seeds": 30, "axes": axes}, SCHEMA, name="long")
    assert points_per_job(long) == int(JOB_SECONDS // point_seconds(long)) == 16
    assert points_per_job(expand({**BIG, "points_per_job": 7}, SCHEMA, name="b")) == 7
    assert points_per_job(expand({**BIG, "points_per_job": 1}, SCHEMA, name="b")) == 1
    assert points_per_job(expand({**BIG, "points_per_job": 500}, SCHEMA, name="b")) == 40


def test_chunks_cover_the_points_in_order():
    sweep = expand({**BIG, "points_per_job": 7}, SCHEMA, name="big")
    parts = chunks(sweep)
    assert [len(part) for part in parts] == [7] * 5 + [5]
    assert [p for part in parts for p in part] == list(sweep.points)
    assert chunk_slices(40, 7)[-1] == (35, 40) and chunk_slices(3, 5) == [(0, 3)]
    assert chunks(sweep) == parts  # the same sweep always gives the same jobs


@pytest.mark.parametrize("value", [0, -1, "some", 2.5, True])
def test_points_per_job_bad_values(value):
    with pytest.raises(SweepError, match="points_per_job"):
        expand({**TINY_JAM, "points_per_job": value}, SCHEMA, name="bad")


# ---------------------------------------------------------------------------- load_sweeps
def write_sweeps(folder, sweeps):
    import yaml

    folder.mkdir(parents=True, exist_ok=True)
    for stem, sweep in sweeps.items():
        (folder / f"{stem}.yaml").write_text(yaml.safe_dump(sweep, sort_keys=False))
    return folder


def test_load_sweeps_with_overrides(tmp_path):
    folder = write_sweeps(tmp_path / "sweeps", {"tiny": TINY_JAM, "other": {"scene": "pipe"}})
    overrides = {"tiny": {"seeds": 1, "set": {"g": 0.1}, "axes": {"density": [0.3]}}}
    sweeps = load_sweeps(folder, SCHEMA, overrides)
    assert list(sweeps) == ["other", "tiny"]  # file-name order
    tiny = sweeps["tiny"]
    assert tiny.seeds == 1 and list(tiny.points) == ["density=0.3"]
    assert tiny.fixed["g"] == "0.1" and list(tiny.fixed) == list(TINY_JAM["set"])
    assert "sweep_overrides/tiny" in tiny.where
    assert sweeps["other"].points == {"base": {}}


def test_load_sweeps_bad_override_names_both(tmp_path):
    folder = write_sweeps(tmp_path / "sweeps", {"tiny": TINY_JAM})
    with pytest.raises(SweepError) as err:
        load_sweeps(folder, SCHEMA, {"tiny": {"set": {"g": 2}}})
    message = str(err.value)
    assert "tiny.yaml" in message and "sweep_overrides/tiny" in message and "set/g" in message


def test_load_sweeps_override_of_no_sweep(tmp_path):
    folder = write_sweeps(tmp_path / "sweeps", {"tiny": TINY_JAM})
    with pytest.raises(SweepError, match="sweep_overrides/tyni.*no sweep 'tyni'.*tiny"):
        load_sweeps(folder, SCHEMA, {"tyni": {"seeds": 1}})


def test_load_sweeps_override_cannot_rename(tmp_path):
    folder = write_sweeps(tmp_path / "sweeps", {"tiny": TINY_JAM})
    with pytest.raises(SweepError, match="sweep_overrides/tiny/name.*cannot rename"):
        load_sweeps(folder, SCHEMA, {"tiny": {"name": "other"}})


def test_load_sweeps_override_by_sweep_name(tmp_path):
    folder = write_sweeps(tmp_path / "sweeps", {"file_stem": {**TINY_JAM, "name": "named"}})
    sweeps = load_sweeps(folder, SCHEMA, {"named": {"seeds": 5}})
    assert sweeps["named"].seeds == 5


def test_load_sweeps_duplicate_name(tmp_path):
    folder = write_sweeps(
        tmp_path / "sweeps",
        {"one": {**TINY_JAM, "name": "same"}, "two": {**TINY_JAM, "name": "same"}},
    )
    with pytest.raises(SweepError, match="duplicate sweep name 'same'.*one.yaml"):
        load_sweeps(folder, SCHEMA)


def test_load_sweeps_missing_folder(tmp_path):
    with pytest.raises(SweepError, match="sweeps_dir"):
        load_sweeps(tmp_path / "nowhere", SCHEMA)


def test_repository_sweeps_and_their_point_names():
    """The result paths results/sweeps/{sweep}/{point}/ of the shipped sweeps."""
    sweeps = load_sweeps(ROOT / "config" / "sweeps", SCHEMA)
    assert list(sweeps["box_entropy"].points) == ["base"]
    assert list(sweeps["jam_snapshots"].points) == ["density=0.15", "density=0.3"]
    density = list(sweeps["jam_density"].points)
    assert density[:3] == ["density=0.05", "density=0.1", "density=0.15"]
    assert density[-1] == "density=1" and len(density) == 32


def test_ci_overrides_downsample_the_same_sweeps():
    """config/ci.yaml runs every sweep of config/sweeps, with the same scene, outputs, axes and
    fixed parameters, in less work (seeds x steps x points x cells). Only the container size
    (H, W) and the fill density may be changed by a fixed-parameter override, to make it
    smaller."""
    overrides = read_yaml(ROOT / "config" / "ci.yaml")["sweep_overrides"]
    full = load_sweeps(ROOT / "config" / "sweeps", SCHEMA)
    ci = load_sweeps(ROOT / "config" / "sweeps", SCHEMA, overrides)
    assert set(overrides) <= set(full) and list(ci) == list(full)
    resizable = {"H", "W", "density"}

    def kept(s):
        return {k: v for k, v in s.fixed.items() if k not in resizable}

    for name, sweep in ci.items():
        assert (sweep.scene, kept(sweep), list(sweep.axes)) == (
            full[name].scene,
            kept(full[name]),
            list(full[name].axes),
        )
        assert sweep.outputs == full[name].outputs

        def work(s):
            cells = int(s.fixed.get("H", 200)) * int(s.fixed.get("W", 20))
            return s.seeds * s.steps * len(s.points) * cells

        assert work(sweep) <= work(full[name]), name


# ---------------------------------------------------------------------------- the two doors
class Accepted(Exception):
    """Raised instead of building the geometry: `lga run` has checked everything."""


def cli_door(monkeypatch, capsys, tmp_path, sweep):
    """(accepted, message) of the `lga run` command the workflow would run for ``sweep``
    (the shell command of workflow/rules/simulate.smk), stopped before anything is simulated."""

    def stop(*args, **kwargs):
        raise Accepted

    monkeypatch.setattr(lga.sim, "simulate", stop)  # run_scene: every check, then simulate
    args = [sweep["scene"]]
    for key, value in sweep.get("set", {}).items():
        args += ["--set", f"{key}={format_value(value)}"]
    args += ["--seeds", seed_range(sweep.get("seeds", 1))]
    options = {"steps": "--steps", "record_every": "--record-every",
               "quiet_steps": "--quiet-steps", "precision_bits": "--precision-bits"}  # fmt: skip
    for key, flag in options.items():
        if key in sweep:
            args += [flag, format_value(sweep[key])]
    for kind in sweep.get("outputs", ["summary"]):
        args += [OUTPUT_FLAGS[kind], str(tmp_path / kind)]
    if "snapshots" in sweep.get("outputs", []):
        args += ["--every", format_value(sweep.get("snapshot_every", 100))]
    try:
        status = cli.main(["run", *args, "--no-progress"])
    except Accepted:
        return True, ""
    err = capsys.readouterr().err
    assert status == 2, err
    return False, err


def workflow_door(sweep):
    try:
        expand(sweep, SCHEMA, name="door", where="sweep file door.yaml")
    except SweepError as err:
        return False, str(err)
    return True, ""


def parameter_cases():
    """(scene, parameter, value, must_fail) from the parameter tables: each bound and a step
    beyond it, a non-integer for an integer, every choice and a wrong one, both flags and a
    word that is not one. Values at a bound may still be refused by a check that involves
    other parameters (H = 3 leaves no room for the neck): then both doors must refuse."""
    for scene, spec in SCENES.items():
        for param in spec.params:
            values = []
            if param.kind is bool:
                values = [(True, False), (False, False), ("maybe", True)]
            elif param.kind is str:
                values = [(choice, False) for choice in param.choices] + [("nowhere", True)]
            else:
                step = 1 if param.kind is int else 0.01
                if param.low is not None:
                    values += [(param.low, False), (param.low - step, True)]
                if param.high is not None:
                    values += [(param.high, False), (param.high + step, True)]
                if param.kind is int:
                    values += [((param.low or 0) + 1.5, True)]
            for value, must_fail in values:
                yield pytest.param(
                    scene, param.name, value, must_fail, id=f"{scene}-{param.name}={value}"
                )


@pytest.mark.parametrize(("scene", "name", "value", "must_fail"), list(parameter_cases()))
def test_doors_agree_on_parameters(monkeypatch, capsys, tmp_path, scene, name, value, must_fail):
    sweep = {"scene": scene, "set": {name: value}, "steps": 10, "outputs": ["summary"]}
    workflow_ok, workflow_message = workflow_door(sweep)
    cli_ok, cli_message = cli_door(monkeypatch, capsys, tmp_path, sweep)
    assert workflow_ok == cli_ok, (workflow_message, cli_message)
    if must_fail:
        assert not workflow_ok
        assert name in workflow_message and name in cli_message


BASE_RUN = {
    "scene": "jam",
    "set": {"H": 60, "W": 20},
    "steps": 10,
    "seeds": 2,
    "outputs": ["summary", "trace", "snapshots"],  # so lga run checks --record-every, --every
}


@pytest.mark.parametrize(
    ("key", "value", "ok"),
    [
        ("steps", 0, False),
        ("steps", -5, False),
        ("steps", 1.5, False),
        ("steps", 1, True),
        ("steps", 10.0, True),
        ("seeds", 0, False),
        ("seeds", 1, True),
        ("precision_bits", 0, False),
        ("precision_bits", 33, False),
        ("precision_bits", 1, True),
        ("precision_bits", 32, True),
        ("quiet_steps", -1, False),
        ("quiet_steps", 0, True),
        ("record_every", 0, False),
        ("record_every", 1, True),
        ("snapshot_every", 0, False),
        ("snapshot_every", 1, True),
    ],
)
def test_doors_agree_on_run_options(monkeypatch, capsys, tmp_path, key, value, ok):
    sweep = {**BASE_RUN, key: value}
    workflow_ok, workflow_message = workflow_door(sweep)
    cli_ok, cli_message = cli_door(monkeypatch, capsys, tmp_path, sweep)
    assert (workflow_ok, cli_ok) == (ok, ok), (workflow_message, cli_message)
    if not ok:
        assert key in workflow_message
        assert {"snapshot_every": "every"}.get(key, key) in cli_message


@pytest.mark.parametrize(
    "key, bad",
    [("density", 1.5), ("density", -0.0001), ("density", True), ("density", float("nan")),
     ("density", "0.5"), ("outlet_width", 4.5), ("outlet_width", 0), ("outlet_width", False)],
)  # fmt: skip
def test_long_axes_get_the_same_verdict_as_item_by_item(key, bad):
    """A long axis of plain numbers is checked by lga.sweeps.spec.plainly_valid, whose every doubt
    goes to jsonschema: one bad value anywhere gives jsonschema's message for that item, and
    a good axis (integers given as 4.0 included) passes."""
    n = FAST_AXIS + 36
    good = (
        [round(0.01 + 0.9 * k / n, 6) for k in range(n)]
        if key == "density"
        else [4.0, *range(5, n + 4)]
    )
    sweep = {**TINY_JAM, "set": {**TINY_JAM["set"], "W": 200}, "axes": {key: good}}
    validate(copy.deepcopy(sweep), SCHEMA)
    where = n // 2
    values = [*good[:where], bad, *good[where + 1 :]]
    from jsonschema import Draft202012Validator

    full = {**sweep, "axes": {key: values}}
    plain = next(iter(Draft202012Validator(SCHEMA).iter_errors(copy.deepcopy(full))), None)
    if plain is None:  # NaN: jsonschema's bounds let it through (lga.model.scenes refuses it later)
        validate(full, SCHEMA)
        return
    with pytest.raises(SweepError, match=rf"key 'axes/{key}/{where}': ") as fast:
        validate(full, SCHEMA)
    assert plain.message in str(fast.value)
