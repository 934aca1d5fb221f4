"""Hostile and damaged input: sweep files, command-line options, result files and caches.

Each case is refused before any work with one line naming the file or the key and what is
allowed, or is recovered from (docs/reliability.md lists them). Sweep files are checked by
lga.sweeps.spec (the workflow's parse step calls load_sweeps), `lga run` by lga.cli.
"""

import os
import signal
import stat
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

import lga.engine.kernels
import lga.options
import lga.sim
import lga.sweeps.points
import lga.sweeps.spec
from lga import cli, io
from lga.errors import SweepError
from lga.sweeps.spec import expand, load_sweeps, read_schema, read_yaml

from .helpers import TINY_JAM, default_sigint
from .test_sweep import SCHEMA, cli_door, workflow_door

ROOT = Path(__file__).resolve().parents[1]


def one_line(message):
    text = str(message)
    assert "\n" not in text.strip() and "Traceback" not in text, text
    return text


def sweep_folder(tmp_path, files):
    """A sweeps folder holding ``files`` (name -> text)."""
    folder = tmp_path / "sweeps"
    folder.mkdir()
    for name, text in files.items():
        if isinstance(text, bytes):
            (folder / name).write_bytes(text)
        else:
            (folder / name).write_text(text)
    return folder


def refused(folder):
    """The one-line SweepError of loading ``folder``'s sweeps."""
    with pytest.raises(SweepError) as err:
        load_sweeps(folder, SCHEMA)
    return one_line(err.value)


# ---------------------------------------------------------------- 1. YAML aliases (a bomb)
def alias_bomb(levels, opening="[", closing="]", item=lambda i: f"*l{i}"):
    """The issue's file: each level lists the previous one ten times, by alias."""
    e = "&l0 [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]"
    for i in range(1, levels):
        e = f"&l{i} {opening}{e}, " + ", ".join([item(i - 1)] * 9) + closing
    return "scene: jam\naxes:\n  density: " + e + "\n"


def mapping_bomb(levels):
    """Aliases of mappings: level i holds ten keys, each the mapping of level i - 1."""
    e = "&m0 {a: 0.1, b: 0.2}"
    for i in range(1, levels):
        keys = ", ".join(f"k{j}: *m{i - 1}" for j in range(9))
        e = f"&m{i} {{k: {e}, {keys}}}"
    return f"scene: jam\nset: {e}\n"


@pytest.mark.parametrize(
    "text",
    [
        alias_bomb(9),  # the 537-byte file (10^9 values)
        alias_bomb(8),  # its shorter variant (10^8 values, a 52 MB message before)
        alias_bomb(7).replace("scene: jam\naxes:\n  density:", "scene: jam\ndescription:"),
        mapping_bomb(8),
    ],
    ids=["issue-bomb", "shorter", "in-description", "mappings"],
)
def test_alias_bomb_is_refused_before_it_is_built(tmp_path, monkeypatch, text):
    def never(*args, **kwargs):
        raise AssertionError("the schema was checked: the file's data was built")

    monkeypatch.setattr(lga.sweeps.spec, "validate", never)
    folder = sweep_folder(tmp_path, {"bomb.yaml": text})
    message = refused(folder)
    assert str(folder / "bomb.yaml") in message
    assert "more than 1,000,000 values" in message and "aliases" in message
    assert len(message) < 300


def test_recursive_alias_is_refused(tmp_path):
    folder = sweep_folder(tmp_path, {"loop.yaml": "scene: jam\naxes: &a {density: [*a]}\n"})
    message = refused(folder)
    assert "loop.yaml" in message and "refers to a value that contains it" in message


@pytest.mark.parametrize("levels", [100, 5000])
def test_deep_nesting_is_refused(tmp_path, levels):
    # 5000 levels: refused by libyaml's own limit (1000 levels, in newer builds) or by ours,
    # whichever parser PyYAML has; 100 levels pass every parser and must meet ours
    text = "scene: jam\nset: " + "[" * levels + "]" * levels
    message = refused(sweep_folder(tmp_path, {"deep.yaml": text}))
    assert "deep.yaml" in message
    if levels < 1000:
        assert f"nested more than {lga.sweeps.spec.MAX_YAML_DEPTH} levels deep" in message


def test_deep_nesting_is_refused_by_the_pure_python_parser(tmp_path, monkeypatch):
    import yaml

    monkeypatch.delattr(yaml, "CSafeLoader", raising=False)
    text = "scene: jam\nset: " + "[" * 5000 + "]" * 5000
    assert "deep.yaml" in refused(sweep_folder(tmp_path, {"deep.yaml": text}))


def test_a_few_aliases_are_still_read(tmp_path):
    text = "scene: jam\nsteps: &n 10\nseeds: *n\nset: {H: 60, W: 20}\naxes: {density: [0.1]}\n"
    sweeps = load_sweeps(sweep_folder(tmp_path, {"ok.yaml": text}), SCHEMA)
    assert (sweeps["ok"].steps, sweeps["ok"].seeds) == (10, 10)


def test_yaml_values_count_aliases_where_they_are_used(tmp_path):
    path = tmp_path / "a.yaml"
    path.write_text("a: &x [1, 2, 3]\nb: [*x, *x]\n")
    data = read_yaml(path)
    assert data == {"a": [1, 2, 3], "b": [[1, 2, 3], [1, 2, 3]]}
    # 1 mapping, 2 keys, a: 1 list + 3, b: 1 list + 2 x 4 = 16 values
    import yaml

    assert lga.sweeps.spec.yaml_values(yaml.compose(path.read_text())) == 16
    with pytest.raises(SweepError, match="more than 15 values"):
        lga.sweeps.spec.yaml_values(yaml.compose(path.read_text()), limit=15)


def test_a_long_value_is_quoted_short(tmp_path):
    """A schema error about a large value quotes only its start."""
    values = ", ".join(["0.5"] * 50_000)
    folder = sweep_folder(tmp_path, {"long.yaml": f"scene: jam\nset: {{g: [{values}]}}\n"})
    message = refused(folder)
    assert "set/g" in message and len(message) < 400


# ---------------------------------------------------------------- 2. distinct axis values
def count_pair_comparisons(monkeypatch):
    import jsonschema._utils

    calls = []
    equal = jsonschema._utils.equal

    def counting(one, two):
        calls.append(1)
        return equal(one, two)

    monkeypatch.setattr(jsonschema._utils, "equal", counting)
    return calls


@pytest.mark.parametrize("n", [2_000, 8_000])
def test_one_text_value_among_numbers_is_refused_by_type_not_by_pairs(monkeypatch, n):
    calls = count_pair_comparisons(monkeypatch)
    values = [0.05 + 0.9 * i / n for i in range(n - 1)] + ["1e-05"]
    with pytest.raises(SweepError) as err:
        expand({"scene": "jam", "axes": {"density": values}}, SCHEMA, name="q", where="sweep q")
    message = one_line(err.value)
    assert f"axes/density/{n - 1}" in message and "1.0e-05" in message
    assert len(calls) <= 10  # the pairwise check compared ~n^2/2 pairs (2,000 values: 2 M)


def test_distinct_values_are_checked_in_one_pass(monkeypatch):
    n = 100_000
    texts = []
    original = lga.sweeps.points.format_value

    def counting(value):
        texts.append(value)
        return original(value)

    monkeypatch.setattr(lga.sweeps.spec, "format_value", counting)
    lga.sweeps.spec.check_axes({"density": [i / n for i in range(n)]})
    assert len(texts) == n
    with pytest.raises(SweepError, match="items 3 and 99999 are the same value 3e-05"):
        lga.sweeps.spec.check_axes({"density": [i / n for i in range(n - 1)] + [3 / n]})


@pytest.mark.parametrize(
    ("key", "axis"),
    [
        ("density", [0.1, 0.2, 0.10]),
        ("density", [1e-7, 1.0000000000001e-07]),
        ("recirculate", [True, False, True]),
        ("outlet_width", [4, 4.0]),
    ],
    ids=["0.1-and-0.10", "same-12-digits", "flags", "int-and-float"],
)
def test_values_that_print_the_same_are_refused(key, axis):
    with pytest.raises(SweepError) as err:
        expand({**TINY_JAM, "axes": {key: axis}}, SCHEMA, name="d", where="sweep file d.yaml")
    message = one_line(err.value)
    assert f"key 'axes/{key}'" in message and "same value" in message


# ---------------------------------------------------------------- too many points
def test_a_product_too_large_is_refused_before_it_is_expanded(tmp_path, monkeypatch):
    def never(*args, **kwargs):
        raise AssertionError("the points were expanded")

    monkeypatch.setattr(lga.sweeps.spec, "expand_points", never)
    monkeypatch.setattr(lga.sweeps.spec, "resolve", never)
    axes = {
        "density": [round(0.1 + 0.01 * i, 2) for i in range(10)],
        "g": [round(0.1 + 0.01 * i, 2) for i in range(10)],
        "p": [round(0.01 * i, 2) for i in range(10)],
        "mu": [round(0.01 * i, 2) for i in range(10)],
        "wall_roughness": [round(0.1 * i, 1) for i in range(10)],
        "landing": [round(0.1 * i, 1) for i in range(10)],
        "outlet_width": list(range(3, 13)),
    }
    import yaml

    folder = sweep_folder(tmp_path, {"huge.yaml": yaml.safe_dump({"scene": "jam", "axes": axes})})
    message = refused(folder)
    assert str(folder / "huge.yaml") in message and "10,000,000 points" in message
    assert f"{lga.sweeps.spec.MAX_POINTS:,}" in message and "density 10 x" in message


def test_the_point_limit():
    assert (
        lga.sweeps.spec.check_size({"density": list(range(100)), "g": list(range(1000))}) == 100_000
    )
    assert (
        lga.sweeps.spec.check_size({"density": list(range(lga.sweeps.spec.MAX_POINTS))})
        == lga.sweeps.spec.MAX_POINTS
    )
    with pytest.raises(SweepError, match="key 'axes'"):
        lga.sweeps.spec.check_size({"density": list(range(lga.sweeps.spec.MAX_POINTS + 1))})
    # 22 axes of 10 values: counted, never listed
    with pytest.raises(SweepError, match="10,000,000,000,000,000,000"):
        lga.sweeps.spec.check_size({f"a{i}": [0] * 10 for i in range(22)})


# ---------------------------------------------------------------- 8. what only the job checked
def test_too_many_seeds_is_refused_by_both_doors(monkeypatch, capsys, tmp_path):
    sweep = {**TINY_JAM, "outputs": ["summary"], "seeds": 1_000_001}
    workflow_ok, workflow_message = workflow_door(sweep)
    cli_ok, cli_message = cli_door(monkeypatch, capsys, tmp_path, sweep)
    assert not workflow_ok and not cli_ok
    assert "key 'seeds'" in workflow_message and "1000000" in workflow_message
    assert "seeds" in cli_message


@pytest.mark.parametrize(
    ("recirculate", "ok"),
    [({}, False), ({"recirculate": False}, False), ({"recirculate": True}, True)],
)
def test_avalanche_output_needs_recirculation(recirculate, ok):
    sweep = {**TINY_JAM, "set": {**TINY_JAM["set"], **recirculate}, "outputs": ["avalanches"]}
    accepted, message = workflow_door(sweep)
    assert accepted == ok, message
    if not ok:
        assert "key 'outputs'" in message and "recirculate" in message


def test_avalanche_output_needs_recirculation_at_every_point():
    sweep = {**TINY_JAM, "axes": {"recirculate": [True, False]}, "outputs": ["avalanches"]}
    accepted, message = workflow_door(sweep)
    assert not accepted and "recirculate" in message


def test_memory_is_checked_by_the_dry_run(monkeypatch):
    monkeypatch.setattr(lga.sweeps.spec, "available_memory", lambda: 200 * 2**20)
    sweep = {**TINY_JAM, "set": {**TINY_JAM["set"], "H": 2000, "W": 2000}, "seeds": 50}
    accepted, message = workflow_door(sweep)
    assert not accepted and "memory" in message and "H=2000, W=2000" in message
    # a cluster job with more memory than this machine
    accepted, message = workflow_door({**sweep, "resources": {"mem_mb": 400_000}})
    assert accepted, message


def test_names_that_do_not_fit_a_file_name(monkeypatch):
    accepted, message = workflow_door({**TINY_JAM, "name": "s" * 251})
    assert accepted, message
    accepted, message = workflow_door({**TINY_JAM, "name": "s" * 252})
    assert not accepted and "sweep name" in message and "252 characters" in message
    monkeypatch.setattr(lga.sweeps.spec, "NAME_MAX", len("density=0.1"))
    assert workflow_door(TINY_JAM)[0]
    accepted, message = workflow_door({**TINY_JAM, "axes": {"density": [0.1, 0.25]}})
    assert not accepted and "point name density=0.25" in message


# ---------------------------------------------------------------- 9. integers >= 2**63
BIG = str(2**63)


@pytest.mark.parametrize(
    ("args", "key"),
    [
        (["--steps", BIG], "steps"),
        (["--seeds", BIG], "seeds"),
        (["--seeds", f"{2**63 - 2}-{BIG}"], "seeds"),
        (["--record-every", BIG, "--out", "{tmp}/t.parquet"], "record_every"),
        (["--snapshot-every", BIG, "--snapshots", "{tmp}/s.npz"], "snapshot_every"),
        (["--quiet-steps", BIG], "quiet_steps"),
        (["--master-seed", BIG], "master_seed"),
        (["--threads", BIG], "threads"),
    ],
)
def test_integers_beyond_int64_exit_2_before_any_work(tmp_path, monkeypatch, capsys, args, key):
    def never(*a, **k):
        raise AssertionError("simulated")

    monkeypatch.setattr(lga.sim, "simulate", never)
    args = [a.format(tmp=tmp_path) for a in args]
    status = cli.main(["run", "jam", "--set", "H=60", "--set", "W=20", *args, "--no-progress"])
    err = capsys.readouterr().err
    assert status == 2, err
    line = one_line(err)
    assert line.startswith(f"lga: error: {key}=") and "2**63 - 1" in line
    assert list(tmp_path.iterdir()) == []


def test_largest_int64_is_accepted():
    assert lga.options.check_option("steps", str(2**63 - 1)) == 2**63 - 1
    assert cli.parse_seeds(f"{2**63 - 1}") == [2**63 - 1]


@pytest.mark.parametrize("key", ["steps", "record_every", "snapshot_every", "quiet_steps"])
def test_sweep_integers_beyond_int64_are_refused(key):
    sweep = {**TINY_JAM, "outputs": ["summary"]}
    accepted, message = workflow_door({**sweep, key: 2**63})
    assert not accepted and f"key '{key}'" in message
    accepted, message = workflow_door({**sweep, key: 2**63 - 1})
    assert accepted, message


# ---------------------------------------------------------------- 11. the seed cap
@pytest.mark.parametrize(
    "seeds",
    ["0-999999,1000000", "1000000,0-999999", "0-499999,500000-1000000", "0-999999,1000000-1000001"],
)
def test_seed_cap_counts_every_part(tmp_path, monkeypatch, capsys, seeds):
    monkeypatch.setattr(lga.sim, "simulate", lambda *a, **k: pytest.fail("simulated"))
    status = cli.main(["run", "jam", "--seeds", seeds, "--no-progress"])
    line = one_line(capsys.readouterr().err)
    assert status == 2 and "seeds=" in line and "at most 1000000" in line


def test_seed_lists_within_the_cap():
    assert cli.parse_seeds("0-9,10") == list(range(11))
    assert len(cli.parse_seeds("0-999998,1000000")) == 1_000_000


# ---------------------------------------------------------------- 13. unreadable files
@pytest.mark.parametrize(
    ("content", "says"),
    [
        ("scene: jam\naxes: {density: [0.1, 0.2}\n", "not valid YAML (line 2, column"),
        (b"scene: jam\ndescription: caf\xe9\n", "not UTF-8 text (byte 27 is 0xe9)"),
        ("scene: !!python/object/apply:os.system ['echo hi']\n", "not valid YAML"),
        ("scene: jam\n\tsteps: 3\n", "not valid YAML"),
        (None, "is a folder, not a file"),
    ],
    ids=["syntax", "latin-1", "python-tag", "tab", "folder"],
)
def test_unreadable_sweep_files_name_the_file(tmp_path, content, says):
    folder = sweep_folder(tmp_path, {} if content is None else {"d.yaml": content})
    if content is None:
        (folder / "d.yaml").mkdir()
    message = refused(folder)
    assert message.startswith(f"sweep file {folder / 'd.yaml'}: ") and says in message


# ---------------------------------------------------------------- 14. rule names
def test_sweeps_whose_rules_would_collide(tmp_path):
    import yaml

    chunked = {**TINY_JAM, "axes": {"density": [0.1, 0.2, 0.3, 0.4]}, "points_per_job": 2}
    single = {**TINY_JAM, "points_per_job": 1}
    folder = sweep_folder(
        tmp_path, {"x.yaml": yaml.safe_dump(chunked), "x_chunk1.yaml": yaml.safe_dump(single)}
    )
    message = refused(folder)
    assert "'simulate_x_chunk1'" in message
    assert str(folder / "x.yaml") in message and str(folder / "x_chunk1.yaml") in message
    # no collision: x has chunks 0 and 1 only; x_chunk1 in chunks makes simulate_x_chunk1_chunk0
    (folder / "x_chunk1.yaml").write_text(yaml.safe_dump({**single, "points_per_job": 2}))
    (folder / "x_chunk2.yaml").write_text(yaml.safe_dump(single))
    assert set(load_sweeps(folder, SCHEMA)) == {"x", "x_chunk1", "x_chunk2"}


def test_schema_file_errors_name_the_file(tmp_path):
    path = tmp_path / "schema.yaml"
    path.write_text("type: [object\n")
    with pytest.raises(SweepError, match=f"schema file {path}: not valid YAML"):
        read_schema(path)


# ---------------------------------------------------------------- 3. damaged result files
def summary_like(path, seed=0):
    rng = np.random.default_rng(seed)
    columns = {
        "scene": np.array(["jam"] * 30, dtype=object),
        "seed": np.arange(30),
        "density": np.full(30, 0.2),
        "flow_rate": rng.random(30),
        "exits": rng.integers(0, 10_000, 30),
        "jammed": rng.random(30) < 0.5,
    }
    io.write_parquet(columns, path, {"scene": "jam", "seed": seed})
    return path


def test_a_truncated_file_is_named_with_the_way_out(tmp_path):
    good = summary_like(tmp_path / "a" / "summary.parquet")
    bad = summary_like(tmp_path / "b" / "summary.parquet", seed=1)
    bad.write_bytes(bad.read_bytes()[: bad.stat().st_size // 2])
    for read in (
        lambda: io.read_many([good, bad]),
        lambda: io.read_frame(bad),
        lambda: io.read_meta(bad),
    ):
        with pytest.raises(io.CorruptFileError) as err:
            read()
        message = one_line(err.value)
        assert message.startswith(f"{bad}: damaged Parquet file") and "delete it" in message
    with pytest.raises(FileNotFoundError):  # a missing file is not called damaged
        io.read_frame(tmp_path / "none.parquet")


def test_the_aggregate_job_names_the_damaged_point(tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(ROOT / "workflow" / "scripts"))
    from aggregate import aggregate

    paths = [summary_like(tmp_path / f"p{i}" / "summary.parquet", seed=i) for i in range(3)]
    paths[1].write_bytes(paths[1].read_bytes()[:100])
    with pytest.raises(io.CorruptFileError, match=f"^{paths[1]}: damaged"):
        aggregate(
            paths,
            ["p0", "p1", "p2"],
            "s",
            ["density"],
            0.95,
            50,
            0,
            tmp_path / "summary.parquet",
            tmp_path / "stats.parquet",
            expect=None,  # not reached: the damaged file is refused first
        )
    assert not (tmp_path / "summary.parquet").exists()


def column_chunk_ends(path):
    """Offset of the last byte of every column chunk (inside its last page's data)."""
    meta = pq.ParquetFile(path).metadata
    ends = {}
    for i in range(meta.num_columns):
        chunk = meta.row_group(0).column(i)
        start = chunk.dictionary_page_offset or chunk.data_page_offset
        ends[chunk.path_in_schema] = start + chunk.total_compressed_size - 1
    return ends


def test_every_page_has_a_checksum(tmp_path):
    """One bit flipped in any column's data is found (it changed a flow rate in the 11th digit
    unseen before)."""
    path = summary_like(tmp_path / "summary.parquet")
    clean = path.read_bytes()
    ends = column_chunk_ends(path)
    assert set(ends) == {"scene", "seed", "density", "flow_rate", "exits", "jammed"}
    for offset in ends.values():
        damaged = bytearray(clean)
        damaged[offset] ^= 0x01
        path.write_bytes(bytes(damaged))
        with pytest.raises(io.CorruptFileError, match="checksum|CRC|crc|corrupt|Couldn't"):
            io.read_frame(path)
        with pytest.raises(io.CorruptFileError):
            io.read_many([path])
    path.write_bytes(clean)
    assert io.read_frame(path)["seed"].tolist() == list(range(30))


def test_no_flipped_bit_in_the_data_goes_unseen(tmp_path):
    """Any one bit flipped anywhere in the column chunks (pages and their headers) is either
    refused or changes nothing that is read."""
    path = summary_like(tmp_path / "summary.parquet")
    clean = path.read_bytes()
    want = io.read_frame(path)
    refused = 0
    for offset in range(4, max(column_chunk_ends(path).values()) + 1):
        damaged = bytearray(clean)
        damaged[offset] ^= 1 << (offset % 8)
        path.write_bytes(bytes(damaged))
        try:
            got = io.read_frame(path)
        except io.CorruptFileError:
            refused += 1
            continue
        assert got.equals(want), offset
    assert refused > 0


# ---------------------------------------------------------------- 4. final_particles
SMALL_LOOP = {"H": 60, "W": 16, "outlet_width": 3, "density": 0.3, "recirculate": True,
              "clog_steps": 50}  # fmt: skip


@pytest.mark.parametrize("recirculate", [True, False])
def test_final_particles_is_what_the_container_holds(recirculate):
    from lga.model.lattice import occupancy

    params = {**SMALL_LOOP, "recirculate": recirculate}
    steps = 2000
    opts = lga.options.RunOptions(steps=steps, seeds=[0, 1], record_every=1, snapshot_every=steps)
    res = lga.sim.run_scene("jam", params, opts)
    summary, trace = res.summary(), res.trace()
    o = res.output
    assert (summary["exits"] > 0).all()  # particles left: the two formulas differ
    for j, seed in enumerate(res.seeds):
        counted = int(occupancy(o.snaps[j, -1]).sum())  # the last snapshot: the final state
        last = trace["particles"][trace["seed"] == seed][-1]
        assert summary["final_particles"][j] == counted == last
    if recirculate:  # every exit re-entered
        assert (summary["final_particles"] == summary["initial_particles"]).all()
    else:
        assert (summary["final_particles"] == summary["initial_particles"] - summary["exits"]).all()
    assert (summary["final_particles"] >= 0).all()


# ---------------------------------------------------------------- 5. file modes
@pytest.mark.parametrize("umask", [0o022, 0o002, 0o077, 0o027])
def test_files_get_the_mode_a_plain_open_gives(tmp_path, umask):
    old = os.umask(umask)
    try:
        io.write_parquet({"a": np.arange(3)}, tmp_path / "t.parquet", {})
        io.write_npz(tmp_path / "s.npz", a=np.arange(3))
        with io.atomic_path(tmp_path / "x.txt") as tmp:
            tmp.write_text("x")
        with open(tmp_path / "plain", "w"):
            pass
    finally:
        os.umask(old)
    want = stat.S_IMODE((tmp_path / "plain").stat().st_mode)
    assert want == 0o666 & ~umask
    for name in ("t.parquet", "s.npz", "x.txt"):
        assert stat.S_IMODE((tmp_path / name).stat().st_mode) == want, name


# ---------------------------------------------------------------- 10. long output names
@pytest.mark.parametrize("length", [248, 251, 255])
def test_the_longest_file_names_are_written(tmp_path, length):
    name = "s" * (length - len(".parquet")) + ".parquet"
    path = tmp_path / name
    stale = tmp_path / f"{io._tmp_prefix(name)}abcd1234.part"  # left by a killed write
    stale.write_bytes(b"PAR1")
    io.write_parquet({"a": np.arange(3)}, path, {"n": length})
    assert [p.name for p in tmp_path.iterdir()] == [name]
    assert io.read_meta(path) == {"n": length}


def test_a_name_too_long_exits_2_before_any_work(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(lga.sim, "simulate", lambda *a, **k: pytest.fail("simulated"))
    long = tmp_path / ("t" * 248 + ".parquet")  # 256 bytes
    status = cli.main(["run", "jam", "--summary", str(tmp_path / "s.parquet"), "--out", str(long),
                       "--no-progress"])  # fmt: skip
    line = one_line(capsys.readouterr().err)
    assert status == 2 and line.startswith("lga: error: out=") and "at most 255 bytes" in line
    assert list(tmp_path.iterdir()) == []


# ---------------------------------------------------------------- 15. the kernel cache
def test_a_damaged_kernel_cache_index_is_rebuilt(tmp_path):
    """An empty or truncated Numba index (lga/__pycache__/*.nbi) made every run die with a
    pickle traceback; now the kernel compiles again and the index is rewritten."""
    (tmp_path / "tiny.py").write_text(
        "from lga.engine.kernels import kernel\n\n\n"
        "@kernel(entry=True)\n"
        "def add(a, b):\n"
        "    return a + b\n\n\n"
        "print(add(1, 2))\n"
    )
    env = {**os.environ, "PYTHONPATH": str(ROOT), "NUMBA_CACHE_DIR": str(tmp_path / "cache")}

    def run():
        done = subprocess.run(
            [sys.executable, "tiny.py"],
            cwd=tmp_path,
            env=env,
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert done.returncode == 0 and done.stdout == "3\n", done.stderr
        return done.stderr

    assert "unreadable" not in run()
    (index,) = (tmp_path / "cache").rglob("*.nbi")
    whole = index.read_bytes()
    for damaged in (b"", whole[: len(whole) // 2], whole[:-3], b"\x80\x04garbage"):
        index.write_bytes(damaged)
        stderr = run()
        assert "unreadable kernel cache" in stderr and "compiling again" in stderr
        assert "unreadable" not in run()  # rewritten: the next process loads it


# ---------------------------------------------------------------- 7. Ctrl-C between chunks
def test_long_runs_are_split_into_calls_with_the_same_result(monkeypatch):
    import lga.engine.simulate

    calls = []
    real = lga.engine.kernels.run

    def counting(*args):
        calls.append(args[-3])  # steps of this call
        return real(*args)

    params = {"H": 64, "W": 16}  # the periodic pipe never stops early
    opts = {"steps": 300, "seeds": [0, 1], "record_every": 1}
    whole = lga.sim.run_scene("pipe", params, lga.options.RunOptions(**opts))
    monkeypatch.setattr(lga.engine.kernels, "run", counting)
    monkeypatch.setattr(
        lga.engine.simulate, "INTERRUPT_UPDATES", 2 * 64 * 16 * 40
    )  # 40 steps a call
    split = lga.sim.run_scene("pipe", params, lga.options.RunOptions(**opts))
    assert len(calls) == 8 and calls[:-1] == [40] * 7 and calls[-1] == 20
    for name in ("final", "rec_part", "rec_mov", "stop_step"):
        assert np.array_equal(getattr(whole.output, name), getattr(split.output, name)), name


def test_ctrl_c_stops_a_run_without_a_progress_bar(tmp_path):
    """`lga run pipe --steps 10**12` (it never stops early) exits 130 on SIGINT, writing nothing;
    before, the one kernel call of all the steps had to return first."""
    script = textwrap.dedent(
        """
        import pathlib, sys
        from lga import cli
        from lga.engine import kernels
        real = kernels.run
        def run(*args):
            pathlib.Path(sys.argv[1]).touch()  # the simulation has started
            return real(*args)
        kernels.run = run
        sys.exit(cli.main(sys.argv[2:]))
        """
    )
    started = tmp_path / "started"
    out = tmp_path / "s.parquet"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    args = ["run", "pipe", "--set", "H=64", "--set", "W=16", "--steps", str(10**12),
            "--summary", str(out), "--no-progress"]  # fmt: skip
    proc = subprocess.Popen([sys.executable, "-c", script, str(started), *args], env=env,
                            stderr=subprocess.PIPE, text=True,
                            preexec_fn=default_sigint)  # fmt: skip
    try:
        for _ in range(600):
            if started.exists() or proc.poll() is not None:
                break
            time.sleep(0.2)
        assert started.exists(), proc.stderr.read() if proc.poll() is not None else "not started"
        proc.send_signal(signal.SIGINT)
        status = proc.wait(timeout=120)  # a liveness bound, not a speed check
    finally:
        if proc.poll() is None:
            proc.kill()
    err = proc.stderr.read()
    assert status == 130 and err.strip() == "lga: interrupted", err
    assert not out.exists() and list(tmp_path.iterdir()) == [started]


# ---------------------------------------------------------------- the workflow's dry run
@pytest.mark.parametrize(
    ("name", "text", "says"),
    [
        ("bomb.yaml", alias_bomb(9), "more than 1,000,000 values"),
        ("tag.yaml", "scene: !!python/object/apply:os.system ['echo hi']\n", "not valid YAML"),
        ("x_chunk0.yaml", "scene: jam\npoints_per_job: 1\n", "'simulate_x_chunk0'"),
    ],
    ids=["alias-bomb", "python-tag", "rule-names"],
)
def test_the_dry_run_refuses_in_one_line(tmp_path, name, text, says):
    from .test_workflow import dry_run_error, importable, make_workflow

    if not importable("snakemake"):
        pytest.skip("snakemake is not installed")
    chunked = {**TINY_JAM, "axes": {"density": [0.1, 0.2, 0.3, 0.4]}, "points_per_job": 2}
    make_workflow(tmp_path, {"x": chunked})
    (tmp_path / "config" / "sweeps" / name).write_text(text)
    out = dry_run_error(tmp_path)
    assert "Traceback" not in out and says in out, out[-3000:]
    (line,) = [line for line in out.splitlines() if says in line]
    assert f"config/sweeps/{name}" in line and len(line) < 400


# ---------------------------------------------------------------- issue 39: misread sweep files
def read_in_a_child(path, timeout=30):
    """``read_yaml(path)`` in a process of at most 2 GB that must end within ``timeout``: a
    read without bound (of /dev/zero) or a blocking one (a FIFO) fails the test, not the
    suite."""
    code = textwrap.dedent(
        f"""
        import resource, sys
        resource.setrlimit(resource.RLIMIT_AS, (2 << 30, 2 << 30))
        from lga.errors import SweepError
        from lga.sweeps.spec import read_yaml
        try:
            read_yaml({str(path)!r}, "sweep file")
        except SweepError as err:
            print(err)
            sys.exit(3)
        """
    )
    try:
        proc = subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, timeout=timeout
        )
    except subprocess.TimeoutExpired:
        pytest.fail(f"reading {path} did not end within {timeout} s")
    assert proc.returncode == 3, proc.stderr[-2000:]
    return one_line(proc.stdout.strip())


@pytest.mark.parametrize(
    ("make", "kind"),
    [
        (lambda path: path.symlink_to("/dev/zero"), "a character device"),
        (lambda path: os.mkfifo(path), "a FIFO (named pipe)"),
    ],
    ids=["symlink-to-dev-zero", "fifo"],
)
def test_a_sweep_file_that_is_not_a_regular_file_is_refused(tmp_path, make, kind):
    path = tmp_path / "d.yaml"
    make(path)
    assert read_in_a_child(path) == f"sweep file {path}: is {kind}, not a regular file"


def test_a_symlink_to_a_sweep_file_is_read(tmp_path):
    real = tmp_path / "real.yaml"
    real.write_text("scene: jam\n")
    (tmp_path / "d.yaml").symlink_to(real)
    assert read_yaml(tmp_path / "d.yaml") == {"scene": "jam"}


@pytest.mark.parametrize(
    ("text", "key", "lines"),
    [
        ("scene: jam\nsteps: 10\nscene: box\n", "scene", (1, 3)),
        ("scene: jam\naxes: {density: [0.2], density: [0.3]}\n", "axes/density", (2, 2)),
        ("scene: jam\nset:\n  g: 0.1\n  p: 0.1\n  g: 0.3\n", "set/g", (3, 5)),
        ("scene: jam\nadapt:\n  axis: density\n  target: 0.01\n  target: 0.02\n",
         "adapt/target", (4, 5)),
    ],
    ids=["top-level", "axes", "set", "adapt"],
)  # fmt: skip
def test_a_key_written_twice_is_refused_naming_it_and_its_lines(tmp_path, text, key, lines):
    folder = sweep_folder(tmp_path, {"d.yaml": text})
    message = refused(folder)
    assert message == (
        f"sweep file {folder / 'd.yaml'}: key '{key}' is written twice (lines {lines[0]} and "
        f"{lines[1]}); YAML keeps only the last: keep one"
    )


def test_merged_keys_are_not_keys_written_twice(tmp_path):
    text = "base: &b {g: 0.1, p: 0.1}\nset:\n  <<: *b\n  g: 0.2\n"
    assert read_yaml(sweep_folder(tmp_path, {"d.yaml": text}) / "d.yaml")["set"] == {
        "g": 0.2,
        "p": 0.1,
    }


def test_an_integer_of_5000_digits_names_the_file_and_the_key(tmp_path):
    folder = sweep_folder(tmp_path, {"d.yaml": "scene: jam\nset:\n  W: " + "1" * 5000 + "\n"})
    message = refused(folder)
    assert message.startswith(f"sweep file {folder / 'd.yaml'}: key 'set/W' (line 3): ")
    assert "5,000 digits" in message and "4300" not in message


@pytest.mark.parametrize(("text", "octal"), [("010", 8), ("-07", -7), ("0_12", 10)])
def test_a_leading_zero_integer_is_refused(tmp_path, text, octal):
    folder = sweep_folder(tmp_path, {"d.yaml": f"scene: jam\nset:\n  outlet_width: {text}\n"})
    message = refused(folder)
    assert message.startswith(f"sweep file {folder / 'd.yaml'}: key 'set/outlet_width' (line 3)")
    assert f"{text} has a leading zero" in message and f"octal number ({octal})" in message


@pytest.mark.parametrize("text", ["0", "10", "0x10", "'010'", "0.10"])
def test_integers_without_a_leading_zero_are_read(tmp_path, text):
    path = sweep_folder(tmp_path, {"d.yaml": f"w: {text}\n"}) / "d.yaml"
    assert read_yaml(path) == {"w": {"0": 0, "10": 10, "0x10": 16, "'010'": "010"}.get(text, 0.1)}


@pytest.mark.parametrize(
    ("text", "fix"), [("1.0e6", "1.0e+6"), ("1e-05", "1.0e-05"), ("2E3", "2.0e+3")]
)
def test_a_number_read_as_text_gets_a_hint_that_yaml_reads(text, fix):
    import yaml

    with pytest.raises(SweepError) as err:
        expand({**TINY_JAM, "set": {**TINY_JAM["set"], "mu": text}}, SCHEMA, name="x")
    message = one_line(err.value)
    assert f"key 'set/mu': '{text}' is not of type 'number'" in message
    assert message.endswith(f"write {fix})")
    assert isinstance(yaml.safe_load(fix), float)  # the hint is what YAML 1.1 reads as a number


@pytest.mark.parametrize(
    ("key", "value", "allowed"),
    [
        ("points_per_job", 0, 'must be an integer >= 1 or "auto"'),
        ("manifests", "yes", 'must be true or false or "auto"'),
    ],
)
def test_a_key_of_alternatives_names_them(key, value, allowed):
    with pytest.raises(SweepError) as err:
        expand({**TINY_JAM, key: value}, SCHEMA, name="x")
    assert one_line(err.value) == f"sweep: key '{key}': {value!r} is not allowed: {allowed}"


def test_too_many_jobs_are_refused_naming_the_key_and_the_count(monkeypatch):
    import lga.sweeps.jobs as jobs

    monkeypatch.setattr(jobs, "MAX_JOBS", 8)
    many = {**TINY_JAM, "axes": {"density": [round(0.1 + 0.01 * i, 2) for i in range(20)]}}
    with pytest.raises(SweepError) as err:
        expand({**many, "points_per_job": 2}, SCHEMA, name="x")
    assert one_line(err.value) == (
        "sweep: key 'points_per_job': 2 makes 10 simulation jobs for 20 points, more than the "
        "8 a sweep may have (each costs the dry run time and memory); use at least 3, or auto"
    )
    assert len(jobs.chunks(expand({**many, "points_per_job": 3}, SCHEMA, name="x"))) == 7
    # auto puts more points in a job instead of making more jobs
    slow = {**many, "steps": 10**6, "seeds": 100}
    assert len(jobs.chunks(expand(slow, SCHEMA, name="x"))) == 7


def test_one_point_per_job_on_a_100000_point_sweep_is_refused():
    axis = [round(0.05 + 1e-6 * i, 7) for i in range(100_000)]
    with pytest.raises(SweepError) as err:
        expand({**TINY_JAM, "axes": {"density": axis}, "points_per_job": 1}, SCHEMA, name="x")
    assert "key 'points_per_job': 1 makes 100,000 simulation jobs" in one_line(err.value)
    assert "use at least 49, or auto" in str(err.value)


# ---------------------------------------------------------------- issue 39: config files, names
def config_schema():
    import yaml

    return yaml.safe_load((ROOT / "workflow" / "schemas" / "config.schema.yaml").read_text())


@pytest.mark.parametrize(("seed", "ok"), [(2**63 - 1, True), (2**63, False)])
def test_master_seed_beyond_int64_is_refused_by_the_config_schema(seed, ok):
    import jsonschema

    errors = list(
        jsonschema.Draft202012Validator(config_schema()).iter_errors({"master_seed": seed})
    )
    master = [e for e in errors if list(e.absolute_path) == ["master_seed"]]
    assert not master if ok else "maximum" in master[0].message


@pytest.mark.parametrize(
    ("text", "says"),
    [
        ("master_seed: 1\nmaster_seed: 2\n", "key 'master_seed' is written twice (lines 1 and 2)"),
        (alias_bomb(9), "more than 1,000,000 values"),
        ("master_seed: 010\n", "010 has a leading zero"),
    ],
    ids=["key-twice", "alias-bomb", "octal"],
)
def test_config_files_get_the_sweep_file_guards(tmp_path, text, says):
    path = tmp_path / "extra.yaml"
    path.write_text(text)
    with pytest.raises(SweepError) as err:
        lga.sweeps.spec.check_config_files([tmp_path / "absent.yaml", path])
    message = one_line(err.value)
    assert message.startswith(f"config file {path}: ") and says in message


def reserved_case(name, **change):
    from lga.sweeps.spec import Sweep

    base = expand(TINY_JAM, SCHEMA, name=name, file=f"config/sweeps/{name}.yaml")
    return {name: Sweep(**{**base.__dict__, **change})}


RESERVED = {
    "kinematic_density": {"scene": "pipe", "axes": ["density"], "use": "measures the pipe"},
    "discharge_width": {"scene": "jam", "outputs": ["trace"], "use": "measures discharge"},
    "interplay": {"scene": "jam", "group": ["interplay", "interplay_p"], "use": "Fig. 24"},
}


@pytest.mark.parametrize(
    ("name", "change", "says"),
    [
        ("kinematic_density", {}, "it needs scene pipe, not jam"),
        ("kinematic_density", {"scene": "pipe", "axes": {}}, "it needs the axis density"),
        ("discharge_width", {}, "it needs key 'outputs' to include trace"),
        ("interplay", {}, "interplay_p missing here, so it would never run"),
    ],
)
def test_a_reserved_sweep_name_that_does_not_fit_is_refused(name, change, says):
    with pytest.raises(SweepError) as err:
        lga.sweeps.spec.check_reserved(reserved_case(name, **change), RESERVED)
    message = one_line(err.value)
    assert message.startswith(
        f"sweep file config/sweeps/{name}.yaml: the sweep name '{name}' is reserved: the workflow"
    )
    assert says in message and "Rename the sweep (key 'name'" in message


def test_a_reserved_name_that_fits_is_accepted():
    sweeps = reserved_case("discharge_width", outputs=["trace", "summary"])
    lga.sweeps.spec.check_reserved(sweeps, RESERVED)
    lga.sweeps.spec.check_reserved(reserved_case("any_name"), RESERVED)
