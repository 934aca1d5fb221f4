"""Large sweeps run with chunk manifests (sweep key `manifests`): which chunk a point is in, the
parameter key of a point, and :func:`lga.sweeps.batch.run_chunk`, which writes exactly the files
`lga batch` writes, skips only points that are complete under the same key, and
writes its manifest last and atomically. (The workflow runs are in test_resume.py.)
"""

import json
import os

import pytest

from lga.errors import ParameterError
from lga.model.scenes import resolve
from lga.sweeps import batch, runner
from lga.sweeps.jobs import (
    MANIFEST_POINTS,
    chunk_index,
    manifest_chunks,
    point_key,
    points_per_job,
    wants_manifests,
)
from lga.sweeps.points import expand_points
from lga.sweeps.spec import expand

from .helpers import TINY_JAM, same_file
from .test_sweep import SCHEMA

FIXED = {"H": "60", "W": "20", "g": "0.2", "p": "0.1", "mu": "0.02", "friction": "true"}
RUN = {"seeds": 2, "steps": 200, "master_seed": 0, "precision_bits": 16, "record_every": 5,
       "snapshot_every": 50, "quiet_steps": 50, "model": "m"}  # fmt: skip
OUTPUTS = ["summary", "trace", "snapshots"]


def chunk(root, points, manifest, **change):
    return batch.run_chunk(
        scene="jam",
        fixed=FIXED,
        points=points,
        outputs=OUTPUTS,
        root=root,
        manifest=manifest,
        sweep="s",
        out=open(os.devnull, "w"),
        **{**RUN, **change},
    )


def points_of(axes):
    return list(expand_points(axes).items())


# ---------------------------------------------------------------- chunks and keys
def sweep_of(densities, **keys):
    return expand({**TINY_JAM, "axes": {"density": densities}, **keys}, SCHEMA, name="s")


def test_manifests_auto_only_above_the_size():
    assert not wants_manifests(sweep_of([0.1, 0.2]))
    assert wants_manifests(sweep_of([0.1, 0.2], manifests=True))
    many = [round(0.05 + k * 1e-4, 4) for k in range(MANIFEST_POINTS + 1)]
    assert wants_manifests(sweep_of(many, points_per_job=100))
    assert not wants_manifests(sweep_of(many, points_per_job=100, manifests=False))


def test_chunk_count_is_a_power_of_two():
    """auto: the power of two at or below the jobs points_per_job gives (chunks of at least
    that many points on average); a number: the one at or above (at most that many)."""
    many = [round(0.05 + k * 1e-4, 4) for k in range(MANIFEST_POINTS + 1)]
    auto = sweep_of(many)
    jobs = -(-len(many) // points_per_job(auto))
    assert jobs == 5  # 483 points a job (0.02 s each), see lga.sweeps.jobs.points_per_job
    assert len(manifest_chunks(auto)) == 4
    assert len(manifest_chunks(sweep_of(many, points_per_job=400))) == 8  # 6 jobs -> 8


def test_changed_point_changes_only_its_own_chunks():
    """Every point is in exactly one chunk; replacing one value moves only the old and the
    new point (their chunks), every other chunk keeps exactly its points."""
    values = [round(0.01 * k, 2) for k in range(1, 81)]
    before = manifest_chunks(sweep_of(values, points_per_job=8, manifests=True))
    assert sorted(p for c in before.values() for p in c) == sorted(f"density={v:g}" for v in values)
    assert len(before) <= 16  # 80 / 8 = 10 jobs -> 16 chunks, empty ones left out
    changed = [0.555 if v == 0.55 else v for v in values]
    after = manifest_chunks(sweep_of(changed, points_per_job=8, manifests=True))
    moved = {chunk_index("density=0.55", 16), chunk_index("density=0.555", 16)}
    for name in set(before) | set(after):
        if int(name.removeprefix("chunk")) in moved:
            continue
        assert before.get(name) == after.get(name), name
    # one more point: the chunk count (a power of two) stays, so does every other chunk
    grown = manifest_chunks(sweep_of([*values, 0.95], points_per_job=8, manifests=True))
    extra = f"chunk{chunk_index('density=0.95', 16)}"
    assert all(grown[n] == before.get(n) for n in grown if n != extra)


def test_point_key_changes_with_any_part_of_the_run():
    spec = {"scene": "jam", "params": {"density": "0.1"}, "seeds": 2, "steps": 200, "model": "m"}
    key = point_key(spec)
    assert point_key(dict(reversed(spec.items()))) == key  # order of the keys does not matter
    for change in ({"seeds": 3}, {"steps": 201}, {"model": "n"}, {"params": {"density": "0.2"}}):
        assert point_key({**spec, **change}) != key, change


def test_resolve_cache_gives_the_same_parameters_and_errors():
    cache = {}
    for values in ({"density": "0.3"}, {"density": "0.9"}, {"density": "0.3", "outlet_width": "8"}):
        assert resolve("jam", {**FIXED, **values}, cache=cache) == resolve(
            "jam", {**FIXED, **values}
        )
    for bad in ({"density": "1.5"}, {"outlet_width": "30"}, {"nope": "1"}):
        with pytest.raises(ParameterError) as cached:
            resolve("jam", {**FIXED, **bad}, cache=cache)
        with pytest.raises(ParameterError) as plain:
            resolve("jam", {**FIXED, **bad})
        assert str(cached.value) == str(plain.value)


# ---------------------------------------------------------------- run_chunk
AXES = {"density": ["0.1", "0.4", "0.7"]}


@pytest.fixture(scope="module")
def first_run(tmp_path_factory):
    """Three points through run_chunk, and the same through `lga batch`."""
    tmp = tmp_path_factory.mktemp("chunk")
    assert chunk(tmp / "m", points_of(AXES), tmp / "m" / "chunks" / "chunk0.json") == (3, 0)
    args = ["jam", *[a for k, v in FIXED.items() for a in ("--set", f"{k}={v}")],
            "--axes", json.dumps(AXES), "--outputs", ",".join(OUTPUTS), "--every", "50",
            "--seeds", "0-1", "--steps", "200", "--record-every", "5", "--quiet-steps", "50",
            "--root", str(tmp / "b")]  # fmt: skip
    assert batch.main(args) == 0
    return tmp


def test_run_chunk_writes_the_files_lga_batch_writes(first_run):
    for name, _ in points_of(AXES):
        for kind in ("summary.parquet", "trace.parquet", "snapshots.npz"):
            same_file(first_run / "b" / name / kind, first_run / "m" / name / kind)
            assert (first_run / "m" / name / kind).read_bytes() == (
                first_run / "b" / name / kind
            ).read_bytes()
        record = json.loads((first_run / "m" / name / batch.RECORD).read_text())
        assert sorted(record["files"]) == ["snapshots.npz", "summary.parquet", "trace.parquet"]
    manifest = json.loads((first_run / "m" / "chunks" / "chunk0.json").read_text())
    assert list(manifest["points"]) == [name for name, _ in points_of(AXES)]
    assert manifest["points"]["density=0.4"] == json.loads(
        (first_run / "m" / "density=0.4" / batch.RECORD).read_text()
    )
    # the manifest's folder holds nothing else: no temporary file left
    assert os.listdir(first_run / "m" / "chunks") == ["chunk0.json"]


def copy_tree(src, dst):
    import shutil

    shutil.copytree(src, dst)
    return dst


def test_rerun_simulates_only_missing_changed_or_damaged_points(first_run, tmp_path):
    root = copy_tree(first_run / "m", tmp_path / "m")
    stamp = {
        name: (root / name / "trace.parquet").stat().st_mtime_ns for name, _ in points_of(AXES)
    }
    manifest = root / "chunks" / "chunk1.json"
    # nothing changed: every point skipped, the files untouched
    assert chunk(root, points_of(AXES), manifest) == (0, 3)
    # a new point: only it runs
    grown = points_of({"density": ["0.1", "0.4", "0.7", "0.5"]})
    assert chunk(root, grown, manifest) == (1, 3)
    # a file damaged after it was recorded (one byte), a record missing (a job killed between
    # its files and its record), a file missing: those three points run again, to the same bytes
    trace = root / "density=0.1" / "trace.parquet"
    data = bytearray(trace.read_bytes())
    data[len(data) // 2] ^= 0xFF
    trace.write_bytes(bytes(data))
    (root / "density=0.4" / batch.RECORD).unlink()
    (root / "density=0.7" / "snapshots.npz").unlink()
    assert chunk(root, grown, manifest) == (3, 1)
    for name, _ in points_of(AXES):
        for kind in ("summary.parquet", "trace.parquet", "snapshots.npz"):
            same_file(first_run / "m" / name / kind, root / name / kind)
    assert (root / "density=0.5" / "trace.parquet").stat().st_mtime_ns > max(stamp.values())
    # a changed run option (steps): every point's key changes, every point runs
    key = json.loads((root / "density=0.1" / batch.RECORD).read_text())["key"]
    assert chunk(root, grown, manifest, steps=150) == (4, 0)
    assert json.loads((root / "density=0.1" / batch.RECORD).read_text())["key"] != key


def test_manifest_is_written_last_and_atomically(first_run, tmp_path, monkeypatch):
    """A chunk stopped partway (here: its third point fails) leaves no manifest, the finished
    points with their records, and no half-written file; the rerun skips those points."""
    root = tmp_path / "m"
    manifest = root / "chunks" / "chunk0.json"
    real = runner.write_outputs
    calls = []

    def failing(res, paths):
        calls.append(paths)
        if len(calls) == 3:
            raise KeyboardInterrupt
        real(res, paths)

    monkeypatch.setattr(runner, "write_outputs", failing)
    with pytest.raises(KeyboardInterrupt):
        chunk(root, points_of(AXES), manifest)
    assert not manifest.exists() and not (root / "chunks").exists()
    assert (root / "density=0.4" / batch.RECORD).exists()
    assert not (root / "density=0.7").exists()
    monkeypatch.setattr(runner, "write_outputs", real)
    assert chunk(root, points_of(AXES), manifest) == (1, 2)
    for name, _ in points_of(AXES):
        for kind in ("summary.parquet", "trace.parquet", "snapshots.npz"):
            same_file(first_run / "m" / name / kind, root / name / kind)
    assert json.loads(manifest.read_text())["points"].keys() == {n for n, _ in points_of(AXES)}
