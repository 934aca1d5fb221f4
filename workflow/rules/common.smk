# Configuration, sweep loading and the helper functions of the rules.
# Everything here runs when Snakemake parses the workflow, so a bad config or sweep file stops
# the run before any job starts, with a message naming the file and the key.

import itertools
import re
from pathlib import Path

import jsonschema
import yaml
from snakemake.exceptions import WorkflowError
from snakemake.utils import validate

from lga.scenes import ParameterError, resolve

# File written by each sweep output kind, and the `lga run` option that writes it.
OUTPUT_FILES = {
    "trace": "trace.parquet",
    "summary": "summary.parquet",
    "snapshots": "snapshots.npz",
    "entropy": "entropy.parquet",
    "spacetime": "spacetime.parquet",
}
OUTPUT_FLAGS = {
    "trace": "--out",
    "summary": "--summary",
    "snapshots": "--snapshots",
    "entropy": "--entropy",
    "spacetime": "--spacetime",
}
# The sweep output each figure reads.
FIGURE_NEEDS = {
    "fig06": "snapshots",
    "fig07": "entropy",
    "fig08": "snapshots",
    "fig09": "trace",
    "fig10": "snapshots",
    "fig11": "spacetime",
    "fig12": "snapshots",
    "fig13": "summary",
}
SINGLE_POINT = "base"  # point name of a sweep without axes
NAME_PATTERN = "[A-Za-z][A-Za-z0-9_]*"  # sweep and animation names (as in the schemas)


def schema_problem(err):
    """One line naming the offending key, from a `validate` error."""
    cause = err.__context__
    if isinstance(cause, jsonschema.ValidationError):
        where = "/".join(str(part) for part in cause.absolute_path)
        return f"key '{where}': {cause.message}" if where else cause.message
    return str(err)


def canonical(value):
    """Canonical text of a parameter value, used both in paths and on the command line.

    Numbers that are equal print the same (0.1, 0.10 -> "0.1"; 1, 1.0 -> "1"), so a point's
    path depends only on its values, not on how the YAML spells them.
    """
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return format(value + 0.0, ".12g")
    return str(value)


def sweep_points(sweep, where):
    """Mapping point name -> {axis: canonical value}, in axis-value order."""
    axes = sweep["axes"]
    keys = sorted(axes)
    points = {}
    for combo in itertools.product(*(axes[key] for key in keys)):
        values = {key: canonical(value) for key, value in zip(keys, combo)}
        name = "_".join(f"{key}={text}" for key, text in values.items()) or SINGLE_POINT
        if name in points:
            raise WorkflowError(
                f"{where}: two axis values give the same point '{name}'"
            )
        points[name] = values
    return points


def load_sweep(path):
    """Read, validate and expand one sweep file."""
    where = f"sweep file {path}"
    with open(path) as handle:
        sweep = yaml.safe_load(handle)
    if not isinstance(sweep, dict):
        raise WorkflowError(f"{where}: expected a mapping of sweep keys")
    try:
        validate(sweep, "../schemas/sweep.schema.yaml")
    except WorkflowError as err:
        raise WorkflowError(f"{where}: {schema_problem(err)}") from None
    sweep.setdefault("name", path.stem)
    if not re.fullmatch(NAME_PATTERN, sweep["name"]):
        raise WorkflowError(
            f"{where}: the file name is not a valid sweep name; set key 'name' "
            "(letters, digits, underscores)"
        )
    both = sorted(set(sweep["set"]) & set(sweep["axes"]))
    if both:
        raise WorkflowError(f"{where}: key 'axes/{both[0]}' is also in 'set'; keep one")
    sweep["file"] = str(path)
    sweep["points"] = sweep_points(sweep, where)
    sweep["fixed"] = {key: canonical(value) for key, value in sweep["set"].items()}
    # the package's own checks too (ranges that depend on other parameters: outlet_width
    # against W, an even W with periodic wrap, a fill the particles fit in, ...)
    for point, values in sweep["points"].items():
        try:
            resolve(sweep["scene"], {**sweep["fixed"], **values})
        except ParameterError as err:
            raise WorkflowError(f"{where}: point {point}: {err}") from None
    return sweep


def load_sweeps(folder):
    """All sweeps of `folder` (*.yaml, *.yml), by name."""
    folder = Path(folder)
    if not folder.is_dir():
        raise WorkflowError(
            f"config key 'sweeps_dir': folder '{folder}' does not exist"
        )
    sweeps = {}
    for path in sorted([*folder.glob("*.yaml"), *folder.glob("*.yml")]):
        sweep = load_sweep(path)
        name = sweep["name"]
        if name in sweeps:
            raise WorkflowError(
                f"sweep file {path}: duplicate sweep name '{name}' (key 'name'), "
                f"also used by {sweeps[name]['file']}"
            )
        sweeps[name] = sweep
    return sweeps


def resolve_source(key, value, need):
    """(sweep, point) named by a config `figures` or `animations` entry."""
    sweep_name, _, point = value.partition("/")
    if sweep_name not in SWEEPS:
        known = ", ".join(SWEEPS) or "none"
        raise WorkflowError(
            f"config key '{key}': unknown sweep '{sweep_name}' (sweeps: {known})"
        )
    sweep = SWEEPS[sweep_name]
    if need not in sweep["outputs"]:
        raise WorkflowError(
            f"config key '{key}': sweep '{sweep_name}' ({sweep['file']}) does not write "
            f"'{need}'; add it to its key 'outputs'"
        )
    if point and point not in sweep["points"]:
        known = ", ".join(sweep["points"])
        raise WorkflowError(
            f"config key '{key}': sweep '{sweep_name}' has no point '{point}' (points: {known})"
        )
    return sweep_name, point or next(iter(sweep["points"]))


def resolve_figures():
    """Mapping figure -> (sweep, point) of every figure the config asks for."""
    figures = {}
    for fig, value in config["figures"].items():
        if value is None:
            continue
        figures[fig] = resolve_source(f"figures/{fig}", value, FIGURE_NEEDS[fig])
        if fig == "fig13" and "density" not in SWEEPS[figures[fig][0]]["axes"]:
            raise WorkflowError(
                f"config key 'figures/fig13': sweep '{value}' has no density axis"
            )
    return figures


# ---- paths ----------------------------------------------------------------------------------


def point_file(sweep, point, kind):
    return f"results/sweeps/{sweep}/{point}/{OUTPUT_FILES[kind]}"


def sweep_files(sweep, kind):
    return [point_file(sweep, point, kind) for point in SWEEPS[sweep]["points"]]


def density_sweeps():
    """Sweeps that get a critical-density table: a density axis and summary output."""
    return [
        name
        for name, sweep in SWEEPS.items()
        if "summary" in sweep["outputs"] and "density" in sweep["axes"]
    ]


def all_targets():
    targets = []
    for name, sweep in SWEEPS.items():
        for kind in sweep["outputs"]:
            targets += sweep_files(name, kind)
        if "summary" in sweep["outputs"]:
            targets += [f"results/sweeps/{name}/summary.parquet"]
            targets += [f"results/sweeps/{name}/stats.parquet"]
    targets += [f"results/sweeps/{name}/critical.parquet" for name in density_sweeps()]
    for fig in FIGURES:
        targets += [f"results/figures/{fig}.png", f"results/figures/{fig}.pdf"]
    targets += [f"results/animations/{name}.gif" for name in ANIMATIONS]
    return targets


# ---- simulate -------------------------------------------------------------------------------


def sim_outputs(sweep):
    """Named outputs of a sweep's simulation rule (wildcards `sweep`, `point`)."""
    pattern = "results/sweeps/{{sweep}}/{{point}}/{file}"
    return {
        kind: pattern.format(file=OUTPUT_FILES[kind])
        for kind in SWEEPS[sweep]["outputs"]
    }


def seed_range(seeds):
    return "0" if seeds == 1 else f"0-{seeds - 1}"


def sim_set_args(wildcards):
    """`--set key=value` for the fixed and the swept parameters of one point."""
    sweep = SWEEPS[wildcards.sweep]
    values = {**sweep["fixed"], **sweep["points"][wildcards.point]}
    return " ".join(f"--set {key}={text}" for key, text in values.items())


def sim_output_args(wildcards, output):
    """The `lga run` options that write each requested output."""
    args = [f"{OUTPUT_FLAGS[kind]} {path}" for kind, path in output.items()]
    if "snapshots" in output.keys():
        args.append(f"--every {SWEEPS[wildcards.sweep]['snapshot_every']}")
    return " ".join(args)


def sim_resource(sweep, key):
    return SWEEPS[sweep]["resources"].get(key, config["sim_resources"][key])


# ---- aggregate ------------------------------------------------------------------------------


def summary_inputs(wildcards):
    sweep = SWEEPS[wildcards.sweep]
    if "summary" not in sweep["outputs"]:
        raise WorkflowError(f"sweep '{wildcards.sweep}' does not write 'summary'")
    return sweep_files(wildcards.sweep, "summary")


def stats_by(wildcards):
    """Columns that identify a point in the summary table."""
    return list(SWEEPS[wildcards.sweep]["axes"]) or ["scene"]


def critical_by(wildcards):
    """Axes other than density: one critical-density row per combination."""
    return [key for key in SWEEPS[wildcards.sweep]["axes"] if key != "density"]


# ---- figures and animations -----------------------------------------------------------------


def figure_input(fig, kind=None):
    """Input file of a figure: its point's output, or every point's for fig12."""
    if fig not in FIGURES:
        raise WorkflowError(
            f"figure {fig} is switched off (config key 'figures/{fig}')"
        )
    sweep, point = FIGURES[fig]
    kind = kind or FIGURE_NEEDS[fig]
    if fig == "fig12":
        return sweep_files(sweep, kind)
    return point_file(sweep, point, kind)


def figure_table(fig, table):
    """An aggregate table (stats, critical) of a figure's sweep."""
    if fig not in FIGURES:
        raise WorkflowError(
            f"figure {fig} is switched off (config key 'figures/{fig}')"
        )
    return f"results/sweeps/{FIGURES[fig][0]}/{table}.parquet"


def figure_labels(fig):
    """Label of each input point of a figure: its axis values ("density = 0.15")."""
    sweep, point = FIGURES[fig]
    points = SWEEPS[sweep]["points"]
    chosen = list(points) if fig == "fig12" else [point]
    return [
        ", ".join(f"{k} = {v}" for k, v in points[p].items()) or sweep for p in chosen
    ]


def animation_input(wildcards):
    if wildcards.name not in ANIMATIONS:
        raise WorkflowError(
            f"no animation '{wildcards.name}' in config key 'animations'"
        )
    return point_file(*ANIMATIONS[wildcards.name], "snapshots")


# ---- parse time: validate and expand --------------------------------------------------------

try:
    validate(config, "../schemas/config.schema.yaml")
except WorkflowError as err:
    raise WorkflowError(f"config: {schema_problem(err)}") from None

SWEEPS = load_sweeps(config["sweeps_dir"])
FIGURES = resolve_figures()
ANIMATIONS = {
    name: resolve_source(f"animations/{name}", value, "snapshots")
    for name, value in config["animations"].items()
    if value is not None
}
