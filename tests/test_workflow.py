"""The Snakemake workflow: bad sweep files stop the dry run; a tiny sweep runs end to end.

The end-to-end test uses one scene's kernel (the jam's, compiled by the engine tests before it),
so it stays in the fast suite.

Each test copies the workflow (Snakefile, workflow/) into a temporary folder with its own
config/, so the repository's results/ is never touched.
"""

import importlib.util
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
import yaml

from .helpers import TINY_JAM

ROOT = Path(__file__).resolve().parents[1]


def importable(name):
    try:
        return importlib.util.find_spec(name) is not None
    except ModuleNotFoundError:
        return False


pytestmark = pytest.mark.skipif(not importable("snakemake"), reason="snakemake is not installed")

# every figure of the default config switched off (a test switches on what it needs)
NO_FIGURES = dict.fromkeys(yaml.safe_load((ROOT / "config" / "config.yaml").read_text())["figures"])
NO_ANIMATIONS = {"box": None, "hopper": None, "pipe": None, "jam": None}


def make_workflow(folder, sweeps, figures=None, animations=None, **config_keys):
    """A copy of the workflow in `folder` with the given sweeps (file stem -> sweep) and any
    further config keys (e.g. sweep_overrides)."""
    shutil.copy(ROOT / "Snakefile", folder / "Snakefile")
    shutil.copytree(
        ROOT / "workflow", folder / "workflow", ignore=shutil.ignore_patterns("__pycache__")
    )
    sweeps_dir = folder / "config" / "sweeps"
    sweeps_dir.mkdir(parents=True)
    for stem, sweep in sweeps.items():
        (sweeps_dir / f"{stem}.yaml").write_text(yaml.safe_dump(sweep))
    config = {
        "sweeps_dir": "config/sweeps",
        "bootstrap_resamples": 50,
        "figures": {**NO_FIGURES, **(figures or {})},
        "animations": {**NO_ANIMATIONS, **(animations or {})},
        **config_keys,
    }
    (folder / "config" / "config.yaml").write_text(yaml.safe_dump(config))
    return folder


def snakemake(folder, *args, timeout=600):
    """`snakemake` in `folder`; its jobs share the suite's Numba cache (the kernel's usual one)."""
    return subprocess.run(
        [sys.executable, "-m", "snakemake", "--workflow-profile", "none", *args],
        cwd=folder,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def dry_run_error(folder):
    result = snakemake(folder, "-n", "--cores", "1")
    assert result.returncode != 0, "the dry run should have failed"
    return result.stdout + result.stderr


def test_good_sweep_dry_run(tmp_path):
    make_workflow(tmp_path, {"tiny_jam": TINY_JAM}, figures={"fig13": "tiny_jam"})
    result = snakemake(tmp_path, "-n", "--cores", "1", "--quiet", "rules")
    assert result.returncode == 0, result.stderr
    out = result.stdout + result.stderr
    assert "simulate_tiny_jam" in out and "critical" in out and "fig13" in out


# Every way a sweep file can be wrong is tested on lga.sweeps.spec itself (test_sweep.py: the same
# cases, and duplicate names); these cases show that the message reaches the workflow's user,
# for a schema error and for a check of the scene's geometry, before any job starts.
@pytest.mark.parametrize(
    ("change", "names"),
    [
        ({"colour": "red"}, ["colour"]),
        ({"set": {**TINY_JAM["set"], "outlet_width": 19}}, ["outlet_width=19", "[1, 18]"]),
    ],
    ids=["unknown-key", "outlet-wider-than-container"],
)
def test_bad_sweep_names_the_key(tmp_path, change, names):
    make_workflow(tmp_path, {"bad": {**TINY_JAM, **change}})
    message = dry_run_error(tmp_path)
    assert "bad.yaml" in message
    for name in names:
        assert name in message


def test_figure_needs_the_right_output(tmp_path):
    make_workflow(tmp_path, {"tiny_jam": TINY_JAM}, figures={"fig07": "tiny_jam"})
    message = dry_run_error(tmp_path)
    assert "figures/fig07" in message and "entropy" in message


def test_bad_config_key(tmp_path):
    make_workflow(tmp_path, {"tiny_jam": TINY_JAM})
    result = snakemake(tmp_path, "-n", "--cores", "1", "--config", "bootstrap_resample=10")
    assert result.returncode != 0
    assert "bootstrap_resample" in result.stdout + result.stderr


def test_bad_kernel_is_refused_naming_the_key_and_the_choices(tmp_path):
    make_workflow(tmp_path, {"tiny_jam": TINY_JAM})
    result = snakemake(tmp_path, "-n", "--cores", "1", "--config", "kernel=fast")
    assert result.returncode != 0
    out = result.stdout + result.stderr
    assert "key 'kernel'" in out and "specialised" in out and "shared" in out, out[-2000:]


def test_bad_study_setting_is_refused_naming_the_key(tmp_path):
    make_workflow(tmp_path, {"tiny_jam": TINY_JAM}, studies={"kinematic": {"coherence_min": 2}})
    message = dry_run_error(tmp_path)
    assert "key 'studies/kinematic/coherence_min'" in message and "maximum" in message


def rule_blocks():
    """(file, rule header, body) of every rule of the workflow, from its text."""
    files = [ROOT / "Snakefile", ROOT / "workflow" / "Snakefile"]
    files += sorted((ROOT / "workflow" / "rules").glob("*.smk"))
    blocks = []
    for path in files:
        lines = path.read_text().splitlines()
        for i, line in enumerate(lines):
            header = re.match(r"^(\s*)rule\b.*:$", line)
            if not header:
                continue
            indent = len(header.group(1))
            body = []
            for nxt in lines[i + 1 :]:
                if nxt.strip() and len(nxt) - len(nxt.lstrip()) <= indent:
                    break
                body.append(nxt.strip())
            blocks.append((path.name, line.strip(), body))
    return blocks


def test_every_rule_without_resources_is_local():
    """A rule that asks for no resources (aggregation, fits, figures, targets) says
    `localrule: True`, and a job with resources (simulation, measurement) goes to the
    scheduler: a cluster run then keeps every short job on the login node."""
    blocks = rule_blocks()
    assert len(blocks) > 30
    wrong = [
        f"{name}: {header}"
        for name, header, body in blocks
        if ("localrule: True" in body) == any(b.startswith("resources:") for b in body)
    ]
    assert not wrong, wrong


def test_point_paths_are_canonical(tmp_path):
    """0.1 and 0.10 name the same point; adding a sweep leaves existing paths alone."""
    spelled = {**TINY_JAM, "axes": {"density": [0.10, 0.4]}}
    make_workflow(tmp_path, {"tiny_jam": spelled})
    result = snakemake(tmp_path, "-n", "--cores", "1", "--printshellcmds")
    assert result.returncode == 0, result.stderr
    assert "results/sweeps/tiny_jam/density=0.1/summary.parquet" in result.stdout
    assert "density=0.10" not in result.stdout


def test_sweep_overrides_change_the_jobs(tmp_path):
    """config sweep_overrides (as config/ci.yaml uses them) are merged onto the sweep file."""
    overrides = {"tiny_jam": {"seeds": 1, "steps": 100, "axes": {"density": [0.3]}}}
    make_workflow(tmp_path, {"tiny_jam": TINY_JAM}, sweep_overrides=overrides)
    result = snakemake(tmp_path, "-n", "--cores", "1", "--printshellcmds")
    assert result.returncode == 0, result.stderr
    assert "results/sweeps/tiny_jam/density=0.3/summary.parquet" in result.stdout
    assert "density=0.1" not in result.stdout and "density=0.4" not in result.stdout
    assert "--seeds 0 --steps 100 " in result.stdout
    assert "--set g=0.2" in result.stdout  # the file's fixed parameters stay


def test_manifests_only_where_no_rule_reads_the_points(tmp_path):
    """A sweep with chunk manifests declares its manifests, not its points' files; `true` on a
    sweep whose per-point files a figure reads stops the dry run naming the key; a rule asked
    for the per-point files of a sweep with manifests stops naming the sweep."""
    sweep = {**TINY_JAM, "axes": {"density": [0.1, 0.2, 0.3, 0.4]}, "points_per_job": 2,
             "manifests": True}  # fmt: skip
    make_workflow(tmp_path, {"tiny_jam": sweep})
    result = snakemake(tmp_path, "-n", "--cores", "1")
    assert result.returncode == 0, result.stderr
    assert "results/sweeps/tiny_jam/chunks/chunk" in result.stdout
    assert "density=0.1/summary.parquet" not in result.stdout
    result = snakemake(tmp_path, "-n", "--cores", "1", "results/sweeps/tiny_jam/waves.parquet")
    out = result.stdout + result.stderr
    assert result.returncode != 0 and "sweep 'tiny_jam'" in out and "manifests" in out
    (tmp_path / "fig").mkdir()
    make_workflow(tmp_path / "fig", {"tiny_jam": sweep}, figures={"fig12": "tiny_jam"})
    message = dry_run_error(tmp_path / "fig")
    assert "tiny_jam.yaml" in message and "key 'manifests': true" in message


def test_axes_too_long_for_a_command_line_without_manifests(tmp_path):
    """A chunk job without manifests gets the axes on its command line, at most 128 kB on
    Linux ("Argument list too long"): 12,000 values (119 kB of JSON, more than the half of it
    that common.smk allows the axes) stop the dry run first, naming the sweep file."""
    values = [round(0.05 + 7e-5 * k, 6) for k in range(12_000)]
    sweep = {**TINY_JAM, "axes": {"density": values}, "points_per_job": 100,
             "manifests": False}  # fmt: skip
    make_workflow(tmp_path, {"tiny_jam": sweep})
    message = dry_run_error(tmp_path)
    assert "tiny_jam.yaml" in message and "'manifests: false'" in message


# the other bad overrides: test_sweep.py (test_load_sweeps_*)
def test_bad_sweep_override(tmp_path):
    overrides = {"tiny_jam": {"set": {"g": 2}}}
    make_workflow(tmp_path, {"tiny_jam": TINY_JAM}, sweep_overrides=overrides)
    message = dry_run_error(tmp_path)
    for name in ["tiny_jam.yaml", "sweep_overrides/tiny_jam", "set/g"]:
        assert name in message


# ~20 s with the jam kernel compiled (the engine tests compile it first), 60-90 s from cold
@pytest.mark.skipif(not importable("lga.cli"), reason="the lga package (CLI) is not importable")
def test_tiny_workflow_end_to_end(tmp_path):
    # One scene (one compiled kernel) keeps this fast; the CI run covers every scene.
    tiny = {**TINY_JAM, "outputs": ["summary", "snapshots", "entropy"]}
    figures = {
        "fig06": "tiny_jam/density=0.4",
        "fig07": "tiny_jam",
        "fig12": "tiny_jam",
        "fig13": "tiny_jam",
    }
    make_workflow(tmp_path, {"tiny_jam": tiny}, figures=figures, animations={"jam": "tiny_jam"})
    result = snakemake(tmp_path, "-j2")
    assert result.returncode == 0, result.stderr[-4000:]

    sweep = tmp_path / "results" / "sweeps" / "tiny_jam"
    summary = pd.read_parquet(sweep / "summary.parquet")
    assert len(summary) == 2 * 2  # one row per run: 2 densities x 2 seeds
    assert sorted(summary["density"].unique()) == [0.1, 0.4]
    stats = pd.read_parquet(sweep / "stats.parquet")
    assert list(stats["density"]) == [0.1, 0.4]
    assert (stats["n_runs"] == 2).all()
    critical = pd.read_parquet(sweep / "critical.parquet")
    assert len(critical) == 1

    check = subprocess.run(
        [
            sys.executable,
            str(ROOT / ".ci" / "check_results.py"),
            "--figures",
            *figures,
            "--animations",
            "jam",
        ],
        cwd=tmp_path,
        capture_output=True,
        text=True,
    )
    assert check.returncode == 0, check.stdout

    # A second run has nothing to do: the outputs are complete and up to date.
    again = snakemake(tmp_path, "-n", "--cores", "1")
    assert again.returncode == 0
    assert "Nothing to be done" in again.stdout + again.stderr


# Config files get the sweep files' YAML guards (lga.sweeps.spec.check_config_files):
# config/config.yaml before Snakemake loads it, a --configfile (which Snakemake loads before the
# workflow runs: an alias bomb there is Snakemake's to refuse) before its values are used.
@pytest.mark.parametrize(
    ("where", "text", "says"),
    [
        ("config", "bomb", "holds more than 1,000,000 values once its aliases"),
        ("configfile", "master_seed: 1\nmaster_seed: 2\n",
         "key 'master_seed' is written twice (lines 1 and 2)"),
        ("configfile", "master_seed: 010\n", "010 has a leading zero"),
        ("config", "master_seed: 9223372036854775808\n",
         "key 'master_seed': 9223372036854775808 is greater than the maximum"),
    ],
    ids=["config-alias-bomb", "configfile-key-twice", "configfile-octal", "master-seed-int64"],
)  # fmt: skip
def test_config_files_are_guarded_like_sweep_files(tmp_path, where, text, says):
    from .test_reliability import alias_bomb

    make_workflow(tmp_path, {"tiny_jam": TINY_JAM})
    text = alias_bomb(9) if text == "bomb" else text  # the 537-byte file, as keys
    config = tmp_path / "config" / "config.yaml"
    if where == "config":
        config.write_text(config.read_text() + text)
    args = ["-n", "--cores", "1"]
    if where == "configfile":
        (tmp_path / "extra.yaml").write_text(text)
        args += ["--configfile", "extra.yaml"]
    result = snakemake(tmp_path, *args, timeout=60)
    out = result.stdout + result.stderr
    assert result.returncode != 0 and "Traceback" not in out and says in out, out[-3000:]


# A sweep named as one the workflow treats specially must be fit for it (config/README.md,
# "Reserved sweep names"; every case of lga.sweeps.spec.check_reserved: test_reliability.py).
@pytest.mark.parametrize(
    ("name", "says"),
    [
        ("kinematic_density", "it needs scene pipe, not jam"),
        ("discharge_width", "it needs scene hopper, not jam"),
        ("interplay", "so it would never run"),
        ("clog_avalanches_flat", "it needs key 'outputs' to include avalanches"),
    ],
)
def test_a_reserved_sweep_name_is_refused_by_the_dry_run(tmp_path, name, says):
    make_workflow(tmp_path, {name: TINY_JAM})
    message = dry_run_error(tmp_path)
    assert f"config/sweeps/{name}.yaml: the sweep name '{name}' is reserved" in message
    assert says in message and "Traceback" not in message
