"""The interplay sweeps in the workflow (Fig. 24): the three measured sweeps are simulated by
interplay_point alone, never a second time by the simulation rules, and the rho_c sweeps
write only their clog records. A dry run of a copy of the workflow with the project's own
interplay sweep files and their CI overrides."""

import yaml

from .test_workflow import ROOT, make_workflow, pytestmark, snakemake  # noqa: F401 (pytestmark: skip without snakemake)

MEASURED = ["interplay", "interplay_params", "interplay_p"]
RHOC = ["interplay_rhoc", "interplay_rhoc_p"]


def jobs(out):
    """Rule name -> job count from the `Job stats` table of a dry run."""
    table = out.split("Job stats:")[1].split("total")[0]
    counts = {}
    for line in table.splitlines():
        parts = line.split()
        if len(parts) == 2 and parts[1].isdigit():
            counts[parts[0]] = int(parts[1])
    return counts


def test_interplay_points_are_simulated_once(tmp_path):
    sweeps = {
        name: yaml.safe_load((ROOT / "config" / "sweeps" / f"{name}.yaml").read_text())
        for name in MEASURED + RHOC
    }
    overrides = yaml.safe_load((ROOT / "config" / "ci.yaml").read_text())["sweep_overrides"]
    make_workflow(tmp_path, sweeps, sweep_overrides={k: overrides[k] for k in sweeps})
    result = snakemake(tmp_path, "-n", "--cores", "1")
    assert result.returncode == 0, result.stderr
    counts = jobs(result.stdout)
    # one point per sweep in CI: three measured points, one table job, one rho_c table
    assert counts["interplay_point"] == 3
    assert counts["interplay_table"] == 1 and counts["interplay_rhoc"] == 1
    assert counts["fig24"] == 1
    simulated = {
        r.removeprefix("simulate_").split("_chunk")[0] for r in counts if r.startswith("simulate_")
    }
    assert simulated == set(RHOC)
    # no summaries, so no generic summary, stats or critical tables
    assert "aggregate" not in counts and "critical" not in counts
