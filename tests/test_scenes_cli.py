"""Scenes build as stated; bad input is rejected by name; outputs round-trip with metadata."""

import json
import subprocess
import sys

import numpy as np
import pyarrow.parquet as pq
import pytest

from lga import cli, io
from lga.scenes import SCENES, ParameterError, build, initial_cells, narrow_rows, resolve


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


BAD = [
    (["run", "jam", "--set", "g=1.2"], "g"),
    (["run", "jam", "--set", "p=-0.1"], "p"),
    (["run", "jam", "--set", "mu=2"], "mu"),
    (["run", "jam", "--set", "density=-0.5"], "density"),
    (["run", "jam", "--set", "density=1.5"], "density"),
    (["run", "jam", "--set", "H=0"], "H"),
    (["run", "jam", "--set", "W=abc"], "W"),
    (["run", "jam", "--set", "outlet_width=19"], "outlet_width"),
    (["run", "jam", "--set", "colour=red"], "colour"),
    (["run", "jam", "--set", "friction_region=some"], "friction_region"),
    (["run", "box", "--set", "periodic=true", "--set", "W=51"], "W"),
    (["run", "box", "--set", "fill_h=200"], "fill_h"),
    (["run", "nosuchscene"], "scene"),
    (["run", "jam", "--seeds", "5-2"], "seeds"),
    (["run", "jam", "--seeds", "a"], "seeds"),
    (["run", "jam", "--steps", "0"], "steps"),
    (["run", "jam", "--precision-bits", "0"], "precision_bits"),
    (["run", "jam", "--snapshots", "x.npz"], "every"),
    (["run", "jam", "--set", "g"], "g"),
    (["run", "jam", "--bogus-flag"], "bogus"),
]


@pytest.mark.parametrize("argv,key", BAD)
def test_bad_input_exits_2_naming_the_key(argv, key, capsys, tmp_path):
    rc = cli.main(argv + ["--out", str(tmp_path / "t.parquet")] if argv[0] == "run" else argv)
    err = capsys.readouterr().err
    assert rc == 2
    assert key in err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "t.parquet").exists()


def test_resolve_checks_python_callers_too():
    with pytest.raises(ParameterError, match="g=1.2"):
        resolve("hopper", {"g": 1.2})
    with pytest.raises(ParameterError, match="density"):
        resolve("box", {"density": 1.0})  # 9604 particles do not fit in 20 x 20 x 7 channels


def test_run_writes_tables_that_round_trip_with_metadata(tmp_path):
    out, summ = tmp_path / "trace.parquet", tmp_path / "summary.parquet"
    snaps = tmp_path / "snaps.npz"
    argv = ["run", "jam", "--set", "density=0.2", "--seeds", "0-2", "--steps", "300",
            "--out", str(out), "--summary", str(summ), "--snapshots", str(snaps), "--every", "100"]  # fmt: skip
    assert cli.main(argv) == 0
    trace = pq.read_table(out)
    assert trace.column_names == ["seed", "step", "outflow", "particles", "moving"]
    assert all(str(t) == "int64" for t in trace.schema.types)
    meta = io.read_meta(out)
    assert meta["scene"] == "jam" and meta["seeds"] == [0, 1, 2] and meta["steps"] == 300
    assert meta["params"]["density"] == 0.2 and meta["params"]["mu"] == 0.02
    assert meta["version"] and meta["precision_bits"] == 16
    df = trace.to_pandas()
    s = pq.read_table(summ).to_pandas()
    assert len(s) == 3 and list(s["seed"]) == [0, 1, 2]
    for col in ("scene", "steps", "stop_step", "initial_particles", "final_particles", "exits",
                "flow_rate", "last_exit_step", "jammed", "g", "p", "mu", "density", "H", "W",
                "outlet_width"):  # fmt: skip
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
    assert cli.main(["run", "box", "--set", "H=30", "--set", "W=30", "--set", "fill_h=10",
                     "--set", "fill_w=10", "--seeds", "0-4", "--steps", "50",
                     "--entropy", str(ent)]) == 0  # fmt: skip
    e = pq.read_table(ent).to_pandas()
    assert list(e["step"]) == list(range(51)) and (e["runs"] == 5).all()
    assert e["entropy"].iloc[-1] > e["entropy"].iloc[0] > 0
    assert (e["binary_entropy"] >= e["entropy"]).all()
    st = tmp_path / "st.parquet"
    assert cli.main(["run", "pipe", "--set", "H=40", "--steps", "20", "--seeds", "0",
                     "--spacetime", str(st)]) == 0  # fmt: skip
    d = pq.read_table(st).to_pandas()
    assert len(d) == 21 * 40 and d["density"].between(0, 7).all()
    assert abs(d[d.step == 0]["density"].mean() - 0.85) < 0.01


def test_scenes_listing_and_module_entry_point():
    r = subprocess.run([sys.executable, "-m", "lga", "scenes", "--json"], capture_output=True,
                       text=True, check=True)  # fmt: skip
    info = json.loads(r.stdout)
    assert set(info) == set(SCENES)
    assert info["jam"]["params"]["mu"]["default"] == 0.02
    assert info["jam"]["params"]["g"]["allowed"] == "float in [0, 1]"
