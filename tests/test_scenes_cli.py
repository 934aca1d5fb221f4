"""Scenes build as stated; bad input is rejected by name; outputs round-trip with metadata."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from lga import cli, io
from lga.errors import ParameterError
from lga.model import scenes
from lga.model.scenes import SCENES, build, initial_cells, narrow_rows, resolve


@pytest.mark.parametrize("name", list(SCENES))
def test_scene_builds_with_defaults(name):
    prm = resolve(name)
    geo = build(name, prm)
    H, W = geo.shape
    assert (H, W) == (prm["H"], prm["W"])
    assert geo.fill.any() and not (geo.fill & geo.solid).any()
    cells = initial_cells(geo, prm["density"], np.random.default_rng(0))
    n = int(np.unpackbits(cells).sum())
    assert n == round(prm["density"] * geo.n_fluid)
    assert not (cells[geo.solid]).any()
    outlet = geo.outlet_cells()
    if name in ("hopper", "jam"):
        # outlet cells only in the bottom row of the neck, exactly outlet_width of them
        rows, cols = np.nonzero(outlet)
        assert set(rows) == {H - 1}
        assert len(cols) == prm["outlet_width"]
        assert cols.max() - cols.min() + 1 == prm["outlet_width"]
    else:
        assert not outlet.any()  # closed box, periodic pipe
    if name == "pipe":
        assert geo.periodic_y and geo.solid[:, 0].all() and geo.solid[:, -1].all()
        assert not geo.solid[:, 1:-1].any()
    if name == "box":
        assert geo.solid[0].all() and geo.solid[-1].all() and geo.solid[:, 0].all()
        assert geo.fill.sum() == prm["fill_h"] * prm["fill_w"]


def test_jam_funnel_and_friction_region():
    prm = resolve("jam")
    geo = build("jam", prm)
    H = prm["H"]
    # the neck: outlet_width open columns over neck_length rows
    neck = ~geo.solid[H - prm["neck_length"] :, 1:-1]
    assert (neck.sum(axis=1) == prm["outlet_width"]).all()
    # funnel falls one row per column into the neck
    region_rows = np.nonzero(geo.friction_region.any(axis=1))[0]
    assert set(region_rows) == set(np.nonzero(narrow_rows(geo.solid))[0])
    assert (
        region_rows.min() == H - prm["neck_length"] - (prm["W"] - 2 - prm["outlet_width"]) // 2 + 1
    )
    all_region = build("jam", resolve("jam", {"friction_region": "all"})).friction_region
    assert (all_region == geo.fluid).all()


def test_full_density_puts_one_particle_in_every_cell():
    prm = resolve("pipe", {"density": 1.0})
    geo = build("pipe", prm)
    cells = initial_cells(geo, 1.0, np.random.default_rng(1))
    counts = np.unpackbits(cells[..., None], axis=-1).sum(axis=-1)
    assert (counts[geo.fluid] == 1).all()
    assert not (cells & 1).any()  # moving directions only


# (arguments, what the one error line says first after "lga: error: "): the key itself, so a
# message that names another key, or none, fails (a bare `key in err` could not fail for `g`:
# every message starts with "lga: error:")
BAD = [
    (["run", "jam", "--set", "g=1.2"], "g="),
    (["run", "jam", "--set", "p=-0.1"], "p="),
    (["run", "jam", "--set", "mu=2"], "mu="),
    (["run", "jam", "--set", "density=-0.5"], "density="),
    (["run", "jam", "--set", "density=1.5"], "density="),
    (["run", "jam", "--set", "H=0"], "H="),
    (["run", "jam", "--set", "W=abc"], "W="),
    (["run", "jam", "--set", "outlet_width=19"], "outlet_width="),
    (["run", "jam", "--set", "colour=red"], "unknown parameter 'colour'"),
    (["run", "jam", "--set", "friction_region=some"], "friction_region="),
    (["run", "box", "--set", "periodic=true", "--set", "W=51"], "W="),
    (["run", "box", "--set", "fill_h=200"], "fill_h="),
    (["run", "nosuchscene"], "scene="),
    (["run", "jam", "--seeds", "5-2"], "seeds="),
    (["run", "jam", "--seeds", "a"], "seeds="),
    (["run", "jam", "--steps", "0"], "steps="),
    (["run", "jam", "--precision-bits", "0"], "precision_bits="),
    (["run", "jam", "--snapshots", "x.npz", "--snapshot-every", "0"], "snapshot_every="),
    (["run", "jam", "--set", "g"], "--set 'g'"),
    (["run", "jam", "--bogus-flag"], "unrecognized arguments: --bogus-flag"),
]


@pytest.mark.parametrize("argv,key", BAD)
def test_bad_input_exits_2_naming_the_key(argv, key, capsys, tmp_path):
    rc = cli.main(argv + ["--out", str(tmp_path / "t.parquet")] if argv[0] == "run" else argv)
    err = capsys.readouterr().err
    assert rc == 2
    assert err.startswith(f"lga: error: {key}"), err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "t.parquet").exists()


def test_a_parameter_set_twice_exits_2_naming_both_values(capsys, tmp_path):
    out = tmp_path / "t.parquet"
    rc = cli.main(["run", "jam", "--set", "g=0.1", "--set", "g=0.3", "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 2 and not out.exists()
    assert err.strip() == (
        "lga: error: --set g: given twice ('0.1' and '0.3'); give each parameter once"
    )


# Bad run options and output paths: (arguments, with {tmp} for the test's folder; the option
# the message names; what the message says is allowed). None of them may simulate anything.
HUGE = ["--seeds", "0-999", "--steps", "100000000"]
BAD_RUNS = {
    # every option has a range, whether or not the output that uses it is asked for
    "steps-zero": (["--steps", "0"], "steps", "int in [1, 2**63 - 1]"),
    "steps-negative": (["--steps", "-5"], "steps", "int in [1, 2**63 - 1]"),
    "steps-not-int": (["--steps", "1.5"], "steps", "int in [1, 2**63 - 1]"),
    "steps-word": (["--steps", "many"], "steps", "int in [1, 2**63 - 1]"),
    "master-seed": (["--master-seed", "-1"], "master_seed", "int in [0, 2**63 - 1]"),
    "precision-bits-low": (["--precision-bits", "0"], "precision_bits", "int in [1, 32]"),
    "precision-bits-high": (["--precision-bits", "33"], "precision_bits", "int in [1, 32]"),
    "record-every-without-out": (["--record-every", "0"], "record_every", "int in [1, 2**63 - 1]"),
    "record-every-with-out": (
        ["--record-every", "-1", "--out", "{tmp}/t.parquet"],
        "record_every",
        "int in [1, 2**63 - 1]",
    ),
    "snapshot-every-without-snapshots": (
        ["--snapshot-every", "0"],
        "snapshot_every",
        "int in [1, 2**63 - 1]",
    ),
    "every-alias": (
        ["--every", "0", "--snapshots", "{tmp}/s.npz"],
        "snapshot_every",
        "int in [1, 2**63 - 1]",
    ),
    "quiet-steps": (["--quiet-steps", "-1"], "quiet_steps", "int in [0, 2**63 - 1]"),
    "threads": (["--threads", "0"], "threads", "int in [1, 2**63 - 1]"),
    "too-many-seeds": (["--seeds", "0-99999999999"], "seeds", "at most 1000000"),
    # output paths, checked before anything runs
    "out-is-a-folder": (["--out", "{tmp}"], "out", "must be a file path, not a folder"),
    "out-ends-in-slash": (["--out", "{tmp}/new/"], "out", "must be a file path"),
    "summary-is-a-folder": (["--summary", "{tmp}/sub"], "summary", "not a folder"),
    "snapshots-is-a-folder": (["--snapshots", "{tmp}/sub"], "snapshots", "not a folder"),
    "entropy-is-a-folder": (["--entropy", "{tmp}/sub"], "entropy", "not a folder"),
    "spacetime-is-a-folder": (["--spacetime", "{tmp}/sub"], "spacetime", "not a folder"),
    "out-under-a-file": (["--out", "{tmp}/file.txt/t.parquet"], "out", "must be in a folder"),
    "out-in-unwritable-folder": (
        ["--summary", "{tmp}/locked/new/s.parquet"],
        "summary",
        "must be in a writable folder",
    ),
    "two-outputs-one-file": (
        ["--out", "{tmp}/a.parquet", "--summary", "{tmp}/a.parquet"],
        "summary",
        "must differ from out",
    ),
    # memory: refused up front with the estimate, the limit and the options to change
    "memory-snapshots": (
        HUGE + ["--snapshots", "{tmp}/s.npz", "--snapshot-every", "1"],
        "memory",
        "--snapshot-every",
    ),
    "memory-trace": (HUGE + ["--out", "{tmp}/t.parquet"], "memory", "--record-every"),
    "memory-entropy": (HUGE + ["--entropy", "{tmp}/e.parquet"], "memory", "--steps"),
    "memory-spacetime": (HUGE + ["--spacetime", "{tmp}/st.parquet"], "memory", "--steps"),
    "memory-grid": (
        ["--set", "H=100000", "--set", "W=100000", "--summary", "{tmp}/s.parquet"],
        "memory",
        "H x W",
    ),
}


@pytest.fixture
def run_folder(tmp_path, monkeypatch):
    """A folder with a sub-folder, a plain file and a folder this process may not write into;
    nothing may be simulated (the checks come first)."""
    import lga.sim

    def no_simulation(*args, **kwargs):
        raise AssertionError("simulated despite bad input")

    monkeypatch.setattr(lga.sim, "simulate", no_simulation)
    (tmp_path / "sub").mkdir()
    (tmp_path / "file.txt").write_text("x")
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o555)
    if os.geteuid() == 0:  # root writes anywhere: refuse access to that folder explicitly
        real_access = os.access
        monkeypatch.setattr(
            io.os, "access", lambda p, mode: Path(p) != locked and real_access(p, mode)
        )
    before = sorted(tmp_path.rglob("*"))
    yield tmp_path
    assert sorted(tmp_path.rglob("*")) == before, "a file or folder was written"
    locked.chmod(0o755)


@pytest.mark.parametrize("args,option,allowed", BAD_RUNS.values(), ids=BAD_RUNS.keys())
def test_bad_run_exits_2_before_any_work(run_folder, capsys, args, option, allowed):
    argv = ["run", "jam", "--no-progress", *(a.format(tmp=run_folder) for a in args)]
    rc = cli.main(argv)
    out, err = capsys.readouterr()
    assert rc == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert lines[0].startswith(f"lga: error: {option}"), lines[0]
    assert allowed in lines[0], lines[0]
    assert out == ""


def test_memory_limit_follows_the_available_memory(run_folder, capsys, monkeypatch):
    import lga.options

    monkeypatch.setattr(lga.options, "available_memory", lambda: 2**20)  # 1 MiB
    argv = ["run", "jam", "--seeds", "0-99", "--summary", str(run_folder / "s.parquet")]
    assert cli.main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert "memory" in err and "limit of 0.8 MiB" in err and len(err.splitlines()) == 1


def test_memory_estimate_scales_with_the_records():
    from lga.options import RunOptions, memory_estimate

    def need(**kw):
        return memory_estimate(RunOptions(**{"steps": 1000, "seeds": [0], **kw}), 64, 64)

    base = need(record_every=0)
    assert base["snapshots"] == base["entropy"] == base["spacetime"] == 0
    # seeds x (steps / interval + 1) records, initial state included
    assert need(snapshot_every=10)["snapshots"] * 1001 == need(snapshot_every=1)["snapshots"] * 101
    assert (
        need(seeds=list(range(10)), spacetime=True)["spacetime"]
        == 10 * need(spacetime=True)["spacetime"]
    )
    # the arrays simulate allocates: at least the packed snapshots, 1 byte per cell
    assert need(snapshot_every=1)["snapshots"] >= 1001 * 64 * 64


def fake_snapshots(path, seeds=(3, 4)):
    n = len(seeds)
    io.write_npz(
        path,
        cells=np.zeros((n, 2, 5, 4), np.uint8),
        locked=np.zeros((n, 2, 5, 4), bool),
        steps=np.array([0, 10]),
        seeds=np.array(seeds),
        meta=json.dumps({"scene": "box"}),
    )


BAD_ANIMATIONS = {
    "fps-zero": (["--fps", "0"], "fps", "float in [0.002, 100]"),
    "fps-high": (["--fps", "1000"], "fps", "float in [0.002, 100]"),
    "fps-word": (["--fps", "fast"], "fps", "float in [0.002, 100]"),
    "scale-zero": (["--scale", "0"], "scale", "int in [1, 16]"),
    "scale-high": (["--scale", "17"], "scale", "int in [1, 16]"),
    "seed-absent": (["--seed", "7"], "seed", "must be one of [3, 4]"),
    "seed-word": (["--seed", "x"], "seed", "must be one of [3, 4]"),
    "out-is-a-folder": (["--out", "{tmp}/sub"], "out", "not a folder"),
    "out-is-the-input": (["--out", "{tmp}/s.npz"], "out", "must differ"),
    "no-such-input": (["{tmp}/none.npz"], "snapshots", "must be an existing file"),
    "input-not-npz": (["{tmp}/file.txt"], "snapshots", "must be a snapshot file"),
    "input-not-snapshots": (["{tmp}/other.npz"], "snapshots", "no array 'cells'"),
}


@pytest.mark.parametrize("args,option,allowed", BAD_ANIMATIONS.values(),
                         ids=BAD_ANIMATIONS.keys())  # fmt: skip
def test_bad_animation_exits_2_writing_nothing(tmp_path, capsys, args, option, allowed):
    fake_snapshots(tmp_path / "s.npz")
    io.write_npz(tmp_path / "other.npz", x=np.zeros(3))
    (tmp_path / "sub").mkdir()
    (tmp_path / "file.txt").write_text("x")
    before = sorted(tmp_path.rglob("*"))
    args = [a.format(tmp=tmp_path) for a in args]
    source = args.pop(0) if not args[0].startswith("--") else str(tmp_path / "s.npz")
    if "--out" not in args:
        args += ["--out", str(tmp_path / "a.gif")]
    rc = cli.main(["animate", source, *args])
    err = capsys.readouterr().err
    assert rc == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"lga: error: {option}"), err
    assert allowed in lines[0], lines[0]
    assert sorted(tmp_path.rglob("*")) == before


def test_animation_of_a_snapshot_file(tmp_path):
    fake_snapshots(tmp_path / "s.npz")
    gif = tmp_path / "new" / "a.gif"
    assert (
        cli.main(
            [
                "animate",
                str(tmp_path / "s.npz"),
                "--out",
                str(gif),
                "--seed",
                "4",
                "--fps",
                "100",
                "--scale",
                "1",
            ]
        )
        == 0
    )
    assert gif.stat().st_size > 0


def test_deprecated_spellings_still_work():
    args = cli._parser().parse_args(["run", "jam", "--every", "7"])
    assert args.snapshot_every == "7"
    assert cli._parser().parse_args(["run", "jam"]).snapshot_every == "100"
    from lga.options import RunOptions

    with pytest.warns(DeprecationWarning):
        opts = RunOptions(steps=5, seeds=[0], bits=8, snap_every=5)
    assert (opts.precision_bits, opts.snapshot_every) == (8, 5)


def test_resolve_checks_python_callers_too():
    with pytest.raises(ParameterError, match="g=1.2"):
        resolve("hopper", {"g": 1.2})
    with pytest.raises(ParameterError, match="density"):
        resolve("box", {"density": 1.0})  # 9604 particles do not fit in 20 x 20 x 7 channels


def test_run_writes_tables_that_round_trip_with_metadata(tmp_path):
    out, summ = tmp_path / "trace.parquet", tmp_path / "summary.parquet"
    snaps = tmp_path / "snaps.npz"
    argv = ["run", "jam", "--set", "density=0.2", "--seeds", "0-2", "--steps", "300",
            "--out", str(out), "--summary", str(summ), "--snapshots", str(snaps), "--snapshot-every", "100"]  # fmt: skip
    assert cli.main(argv) == 0
    trace = pq.read_table(out)
    assert trace.column_names == ["seed", "step", "outflow", "particles", "moving"]
    assert all(str(t) == "int64" for t in trace.schema.types)
    meta = io.read_meta(out)
    assert meta["scene"] == "jam" and meta["seeds"] == [0, 1, 2] and meta["steps"] == 300
    assert meta["params"]["density"] == 0.2 and meta["params"]["mu"] == scenes.MU_JAM
    assert meta["params"]["load_ref"] == scenes.LOAD_REF_JAM
    assert meta["version"] and meta["precision_bits"] == 16
    df = trace.to_pandas()
    s = pq.read_table(summ).to_pandas()
    assert len(s) == 3 and list(s["seed"]) == [0, 1, 2]
    for col in (
        "scene",
        "steps",
        "stop_step",
        "initial_particles",
        "final_particles",
        "exits",
        "flow_rate",
        "last_exit_step",
        "jammed",
        "g",
        "p",
        "mu",
        "density",
        "H",
        "W",
        "outlet_width",
    ):
        assert col in s.columns, col
    # bookkeeping: particles left + exited = initial, per seed and per step
    for seed, grp in df.groupby("seed"):
        row = s[s.seed == seed].iloc[0]
        assert grp["outflow"].sum() == row["exits"]
        left = row["initial_particles"] - grp["outflow"].cumsum()
        assert (grp["particles"].to_numpy() == left.to_numpy()).all()
    assert (s["flow_rate"] == s["exits"] / 300).all()
    data = io.read_npz(snaps)
    assert data["cells"].shape == (3, 4, 200, 20) and data["cells"].dtype == np.uint8
    assert list(data["steps"]) == [0, 100, 200, 300]
    assert json.loads(str(data["meta"]))["scene"] == "jam"
    # same seed, same tables
    out2 = tmp_path / "trace2.parquet"
    argv2 = argv[:]
    argv2[argv2.index(str(out))] = str(out2)
    assert cli.main(argv2) == 0
    assert pq.read_table(out2).equals(trace)
    gif = tmp_path / "jam.gif"
    assert cli.main(["animate", str(snaps), "--out", str(gif), "--seed", "1"]) == 0
    assert gif.stat().st_size > 0


def test_entropy_and_spacetime_outputs(tmp_path):
    ent = tmp_path / "e.parquet"
    assert (
        cli.main(
            [
                "run",
                "box",
                "--set",
                "H=30",
                "--set",
                "W=30",
                "--set",
                "fill_h=10",
                "--set",
                "fill_w=10",
                "--seeds",
                "0-4",
                "--steps",
                "50",
                "--entropy",
                str(ent),
            ]
        )
        == 0
    )
    e = pq.read_table(ent).to_pandas()
    assert list(e["step"]) == list(range(51)) and (e["runs"] == 5).all()
    assert e["entropy"].iloc[-1] > e["entropy"].iloc[0] > 0
    assert (e["binary_entropy"] >= e["entropy"]).all()
    st = tmp_path / "st.parquet"
    assert (
        cli.main(
            [
                "run",
                "pipe",
                "--set",
                "H=40",
                "--steps",
                "20",
                "--seeds",
                "0",
                "--spacetime",
                str(st),
            ]
        )
        == 0
    )
    d = pq.read_table(st).to_pandas()
    assert len(d) == 21 * 40 and d["density"].between(0, 7).all()
    assert abs(d[d.step == 0]["density"].mean() - 0.85) < 0.01


def test_scenes_listing_and_module_entry_point():
    r = subprocess.run([sys.executable, "-m", "lga", "scenes", "--json"], capture_output=True,
                       text=True, check=True)  # fmt: skip
    info = json.loads(r.stdout)
    assert set(info) == set(SCENES)
    assert info["jam"]["params"]["mu"]["default"] == scenes.MU_JAM
    assert info["jam"]["params"]["g"]["allowed"] == "float in [0, 1]"
