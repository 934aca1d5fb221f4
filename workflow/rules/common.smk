# Configuration, sweep loading and the helper functions of the rules.
# Everything here runs when Snakemake parses the workflow, so a bad config or sweep file stops
# the run before any job starts, with a message naming the file and the key. Reading, checking
# and expanding the sweeps (overrides, canonical values, point names, the product of the axes)
# is done by lga.sweeps.spec (unit tests: tests/test_sweep.py); this file adds paths and rule inputs.

import json
import shlex

import jsonschema
from snakemake.exceptions import WorkflowError
from snakemake.utils import validate

from lga.engine.mode import set_kernel_mode
from lga.errors import SweepError
from lga.sweeps.jobs import (
    chunk_slices,
    job_size,
    manifest_chunks,
    points_per_job,
    wants_manifests,
)
from lga.sweeps.points import NAME_PATTERN, OUTPUT_FILES, OUTPUT_FLAGS, seed_range
from lga.sweeps.spec import (
    check_config_files,
    check_reserved,
    load_sweeps,
    read_schema,
)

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
    "fig14": "summary",
    "fig15": "trace",
    "fig19": "avalanches",
}
# The snapshot figures, each made by its own copy of the snapshot rule in figures.smk. Per
# figure its title, number of panels, report category, and whether every point of the sweep is
# drawn (one row each) or only the figure's point.
SNAPSHOT_FIGURES = {
    "fig06": {
        "title": "Box: particles spreading from the corner",
        "panels": 6,
        "category": "Box",
        "every_point": False,
    },
    "fig08": {
        "title": "Hopper: discharge through the funnel",
        "panels": 6,
        "category": "Hopper",
        "every_point": False,
    },
    "fig10": {
        "title": "Pipe: density waves in a periodic pipe",
        "panels": 8,
        "category": "Pipe",
        "every_point": False,
    },
    "fig12": {
        "title": "Jamming: flowing and jammed states",
        "panels": 5,
        "category": "Jamming",
        "every_point": True,
    },
}


def schema_problem(err):
    """One line naming the offending key, from a `validate` error."""
    cause = err.__context__
    if isinstance(cause, jsonschema.ValidationError):
        where = "/".join(str(part) for part in cause.absolute_path)
        return f"key '{where}': {cause.message}" if where else cause.message
    return str(err)


def read_sweeps():
    """Every sweep of config `sweeps_dir` with config `sweep_overrides` merged on, expanded
    and checked by lga.sweeps.spec (schema: sweep.schema.yaml plus the scene part from lga.model.scenes).
    """
    schema = read_schema(workflow.source_path("../schemas/sweep.schema.yaml"))
    try:
        return load_sweeps(config["sweeps_dir"], schema, config["sweep_overrides"])
    except SweepError as err:
        raise WorkflowError(str(err)) from None


def resolve_source(key, value, need):
    """(sweep, point) named by a config `figures` or `animations` entry."""
    sweep_name, _, point = value.partition("/")
    if sweep_name not in SWEEPS:
        known = ", ".join(SWEEPS) or "none"
        raise WorkflowError(
            f"config key '{key}': unknown sweep '{sweep_name}' (sweeps: {known})"
        )
    sweep = SWEEPS[sweep_name]
    if need not in sweep.outputs:
        raise WorkflowError(
            f"config key '{key}': sweep '{sweep_name}' ({sweep.file}) does not write "
            f"'{need}'; add it to its key 'outputs'"
        )
    if point and point not in sweep.points:
        known = ", ".join(sweep.points)
        raise WorkflowError(
            f"config key '{key}': sweep '{sweep_name}' has no point '{point}' (points: {known})"
        )
    return sweep_name, point or next(iter(sweep.points))


def resolve_figures():
    """Mapping figure -> (sweep, point) of every figure the config asks for."""
    figures = {}
    for fig, value in config["figures"].items():
        if value is None:
            continue
        figures[fig] = resolve_source(f"figures/{fig}", value, FIGURE_NEEDS[fig])
        if fig == "fig13" and "density" not in SWEEPS[figures[fig][0]].axes:
            raise WorkflowError(
                f"config key 'figures/fig13': sweep '{value}' has no density axis"
            )
    return figures


# ---- paths ----------------------------------------------------------------------------------


def point_file(sweep, point, kind):
    return f"results/sweeps/{sweep}/{point}/{OUTPUT_FILES[kind]}"


def sweep_files(sweep, kind):
    """Every point's file of one kind, as the inputs of a rule that reads them all. A sweep
    run with manifests does not declare these files (uses_manifests)."""
    if uses_manifests(sweep):
        raise WorkflowError(
            f"sweep '{sweep}' ({SWEEPS[sweep].file}) runs with chunk manifests (key "
            f"'manifests', {len(SWEEPS[sweep].points):,} points), so a rule cannot take its "
            "per-point files as inputs; set 'manifests: false' in it to declare them"
        )
    return [point_file(sweep, point, kind) for point in SWEEPS[sweep].points]


def point_targets(sweep):
    """What stands for a sweep's per-point files among the targets: the files themselves, or
    the chunk manifests of a sweep run with manifests."""
    if uses_manifests(sweep):
        return sweep_manifests(sweep)
    return [
        point_file(sweep, p, kind)
        for kind in SWEEPS[sweep].outputs
        for p in SWEEPS[sweep].points
    ]


def density_sweeps():
    """Sweeps that get a critical-density table: a density axis and summary output."""
    return [
        name
        for name, sweep in SWEEPS.items()
        if "summary" in sweep.outputs and "density" in sweep.axes
    ]


def all_targets():
    targets = []
    for name, sweep in SWEEPS.items():
        targets += point_targets(name)
        if "summary" in sweep.outputs:
            targets += [f"results/sweeps/{name}/summary.parquet"]
            targets += [f"results/sweeps/{name}/stats.parquet"]
    targets += [f"results/sweeps/{name}/critical.parquet" for name in density_sweeps()]
    targets += [
        f"results/sweeps/{name}/waves.parquet"
        for name, sweep in SWEEPS.items()
        if "spacetime" in sweep.outputs
    ]
    for fig in FIGURES:
        targets += [f"results/figures/{fig}.png", f"results/figures/{fig}.pdf"]
    targets += [f"results/animations/{name}.gif" for name in ANIMATIONS]
    return targets


# ---- simulate -------------------------------------------------------------------------------


def sim_outputs(sweep):
    """Named outputs of a sweep's simulation rule (wildcards `sweep`, `point`)."""
    pattern = "results/sweeps/{{sweep}}/{{point}}/{file}"
    return {
        kind: pattern.format(file=OUTPUT_FILES[kind]) for kind in SWEEPS[sweep].outputs
    }


def sim_set_args(wildcards):
    """`--set key=value` for the fixed and the swept parameters of one point."""
    values = SWEEPS[wildcards.sweep].params(wildcards.point)
    return " ".join(f"--set {key}={text}" for key, text in values.items())


def sim_output_args(wildcards, output):
    """The `lga run` options that write each requested output."""
    args = [f"{OUTPUT_FLAGS[kind]} {path}" for kind, path in output.items()]
    if "snapshots" in output.keys():
        args.append(f"--every {SWEEPS[wildcards.sweep].snapshot_every}")
    return " ".join(args)


def scene_model(scene):
    """The package version and a digest of a scene's default parameters (job provenance)."""
    import hashlib
    import json

    import lga
    from lga.model.scenes import get_scene

    defaults = json.dumps(get_scene(scene).defaults(), sort_keys=True, default=str)
    return f"lga {lga.__version__}, defaults {hashlib.sha256(defaults.encode()).hexdigest()[:12]}"


def sim_resource(sweep, key):
    return SWEEPS[sweep].resources.get(key, config["sim_resources"][key])


def sim_chunks(sweep):
    """(start, stop) in the point order of each chunk job of a sweep (lga.sweeps.jobs.chunks)."""
    return chunk_slices(len(SWEEPS[sweep].points), points_per_job(SWEEPS[sweep]))


def chunk_outputs(sweep, start, stop):
    """Every file of the points [start, stop) of a sweep: the outputs of its chunk job."""
    points = list(SWEEPS[sweep].points)[start:stop]
    kinds = SWEEPS[sweep].outputs
    return [point_file(sweep, p, kind) for p in points for kind in kinds]


# Sweeps with chunk manifests (sweep key `manifests`, lga.sweeps.jobs.manifest_chunks): one rule
# with a `chunk` wildcard per sweep, whose job declares only results/sweeps/NAME/chunks/chunkI.json
# and writes its points' files and records (lga.sweeps.batch.run_chunk). Snakemake's cost is per
# declared file and job (a 100,000-point sweep declares 256 manifests, not 100,000 files).
MANIFEST_CHUNKS = {}


def point_readers():
    """Sweeps whose per-point files other rules take as inputs (figures, animations, the
    discharge, clogging, avalanche and wave tables) or write (the pipe sweeps' in-memory
    jobs): these declare every file."""
    names = {sweep for sweep, _ in FIGURES.values()}
    names |= {sweep for sweep, _ in ANIMATIONS.values()}
    names |= set(present([*DISCHARGE_SWEEPS.values(), AVALANCHE_FLAT, INTERPLAY_RHOC]))
    # the pipe sweeps: their in-memory jobs write the per-point files
    names |= set(present(KINEMATIC_SWEEPS.values()))
    readers = {"spacetime", "avalanches"}
    return names | {n for n, sw in SWEEPS.items() if readers & set(sw.outputs)}


def uses_manifests(sweep):
    """Whether a sweep runs with chunk manifests: the key `manifests` asks for them
    (lga.sweeps.jobs.wants_manifests) and no rule reads its per-point files."""
    if sweep not in MANIFEST_CHUNKS:
        sw = SWEEPS[sweep]
        chunked = wants_manifests(sw) and sweep not in point_readers()
        if sw.manifests is True and not chunked:
            raise WorkflowError(
                f"{sw.where}: key 'manifests': true, but other rules read this sweep's "
                "per-point files (figures, animations, discharge, clogging or wave tables); "
                "set it to auto or false"
            )
        MANIFEST_CHUNKS[sweep] = manifest_chunks(sw) if chunked else None
    return MANIFEST_CHUNKS[sweep] is not None


def manifest_file(sweep, chunk):
    return f"results/sweeps/{sweep}/chunks/{chunk}.json"


def sweep_manifests(sweep):
    """The chunk manifests of a sweep run with manifests: the inputs of its tables."""
    uses_manifests(sweep)
    return [manifest_file(sweep, chunk) for chunk in MANIFEST_CHUNKS[sweep]]


def chunk_points(wildcards):
    """(name, {axis: text}) of every point of one chunk (params of the chunk job)."""
    sweep = SWEEPS[wildcards.sweep]
    names = MANIFEST_CHUNKS[wildcards.sweep].get(wildcards.chunk)
    if names is None:
        raise WorkflowError(f"sweep '{wildcards.sweep}' has no {wildcards.chunk}")
    return [(name, sweep.points[name]) for name in names]


# Longest shell command a job may have: `bash -c CMD` passes CMD as one argument, at most
# 32 pages (MAX_ARG_STRLEN) on Linux; a longer one fails with "Argument list too long".
MAX_COMMAND = 131072


def chunk_args(sweep):
    """`lga batch` options of a sweep: fixed parameters, axes (JSON), outputs."""
    sw = SWEEPS[sweep]
    sets = [f"--set {key}={text}" for key, text in sw.fixed.items()]
    axes = shlex.quote(json.dumps(sw.axes, separators=(",", ":")))
    if len(axes) > MAX_COMMAND // 2:
        raise WorkflowError(
            f"{sw.where}: its axes ({len(axes):,} characters as JSON) do not fit on the command "
            f"line of a chunk job (Linux allows {MAX_COMMAND:,} bytes); remove key "
            "'manifests: false' (a sweep with manifests passes its points to the job otherwise)"
        )
    return " ".join([*sets, f"--axes {axes}", f"--outputs {','.join(sw.outputs)}"])


# ---- aggregate ------------------------------------------------------------------------------


def summary_inputs(wildcards):
    if "summary" not in SWEEPS[wildcards.sweep].outputs:
        raise WorkflowError(f"sweep '{wildcards.sweep}' does not write 'summary'")
    if uses_manifests(wildcards.sweep):
        return sweep_manifests(wildcards.sweep)
    return sweep_files(wildcards.sweep, "summary")


def stats_by(wildcards):
    """Columns that identify a point in the summary table."""
    return list(SWEEPS[wildcards.sweep].axes) or ["scene"]


def critical_by(wildcards):
    """Axes other than density: one critical-density row per combination."""
    return [key for key in SWEEPS[wildcards.sweep].axes if key != "density"]


# ---- figures and animations -----------------------------------------------------------------


def every_point(fig):
    """Whether a figure draws every point of its sweep."""
    return SNAPSHOT_FIGURES.get(fig, {}).get("every_point", False)


def figure_input(fig, kind=None):
    """Input file of a figure: its point's output, or every point's for a snapshot figure
    that draws every point (SNAPSHOT_FIGURES)."""
    if fig not in FIGURES:
        raise WorkflowError(
            f"figure {fig} is switched off (config key 'figures/{fig}')"
        )
    sweep, point = FIGURES[fig]
    kind = kind or FIGURE_NEEDS[fig]
    if every_point(fig):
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
    points = SWEEPS[sweep].points
    chosen = list(points) if every_point(fig) else [point]
    return [
        ", ".join(f"{k} = {v}" for k, v in points[p].items()) or sweep for p in chosen
    ]


def animation_input(wildcards):
    if wildcards.name not in ANIMATIONS:
        raise WorkflowError(
            f"no animation '{wildcards.name}' in config key 'animations'"
        )
    return point_file(*ANIMATIONS[wildcards.name], "snapshots")


#: the paper's figures (`snakemake paper` draws only these, and the animations)
PAPER_FIGURES = [f"fig{n:02d}" for n in range(6, 14)]


def paper_targets():
    """Figs. 6-13 (those switched on) and the animations: what `snakemake -j2 paper` makes."""
    targets = []
    for fig in PAPER_FIGURES:
        if fig in FIGURES:
            targets += [f"results/figures/{fig}.png", f"results/figures/{fig}.pdf"]
    targets += [f"results/animations/{name}.gif" for name in ANIMATIONS]
    return targets


# ---- parse time: validate and expand --------------------------------------------------------

# The --configfile files: Snakemake loaded them before the workflow ran (an alias bomb there is
# Snakemake's to refuse), and its loader takes a key written twice or `010` (octal) silently.
try:
    check_config_files(list(workflow.overwrite_configfiles or []))
except SweepError as err:
    raise WorkflowError(str(err)) from None

try:
    validate(config, "../schemas/config.schema.yaml")
except WorkflowError as err:
    raise WorkflowError(f"config: {schema_problem(err)}") from None

# the compiled kernel of the jobs: $LGA_KERNEL, which they inherit (on a cluster too: sbatch
# --export=ALL)
set_kernel_mode(config.get("kernel"))

SWEEPS = read_sweeps()
# Adaptive sweeps (key `adapt`) run in rounds, by rules of their own (rules/adapt.smk).
ADAPTIVE = {name: SWEEPS.pop(name) for name in [n for n in SWEEPS if SWEEPS[n].adapt]}
FIGURES = resolve_figures()
ANIMATIONS = {
    name: resolve_source(f"animations/{name}", value, "snapshots")
    for name, value in config["animations"].items()
    if value is not None
}


# ---- discharge and kinematic waves (rules/discharge.smk) ----------------------------------

# Source sweeps (config/sweeps/NAME.yaml); a figure whose sweeps are missing is skipped.
DISCHARGE_SWEEPS = {
    "width": "discharge_width",
    "walls": "discharge_walls",
    "height": "discharge_height",
}
KINEMATIC_SWEEPS = {
    "density": "kinematic_density",
    "map": "kinematic_map",
    "checks": "kinematic_checks",
    "gp": "kinematic_gp",
}
# The pipe sweeps are simulated only by their in-memory jobs (rules/discharge.smk), which
# write the points' run summaries too: simulate.smk has no jobs for them, so they can have no
# output but `summary`.
MEASURED_IN_MEMORY = set(KINEMATIC_SWEEPS.values())  # (checked at the end of this file)
BEYOND_FIGURES = {
    "fig16": [DISCHARGE_SWEEPS[key] for key in ("width", "walls", "height")],
    "fig17": [KINEMATIC_SWEEPS["density"]],
    "fig18": [KINEMATIC_SWEEPS[key] for key in ("map", "checks")],
    "fig20": [KINEMATIC_SWEEPS[key] for key in ("density", "gp")],
}
# The studies' settings (config `studies`; their meaning: workflow/schemas/config.schema.yaml).
# The wall-free outlet widths of the Beverloo fit of record: D <= this.
BEVERLOO_MAX_WIDTH = config["studies"]["discharge"]["beverloo_max_width"]
# Steps between the byte grids the pipe's flux is measured on.
FLUX_EVERY = config["studies"]["kinematic"]["flux_every"]
# Seconds per step of a pipe run measured in memory: the size of its jobs (kinematic_chunks).
KINEMATIC_RUN_STEP_SECONDS = config["studies"]["kinematic"]["run_step_seconds"]
# Ridge coherence at and above which (with a speed CI excluding 0) waves count as present.
COHERENCE_MIN = config["studies"]["kinematic"]["coherence_min"]


def present(names):
    return [name for name in names if name in SWEEPS]


def beyond_figures():
    return [fig for fig, names in BEYOND_FIGURES.items() if set(names) <= set(SWEEPS)]


def kinematic_chunks(sweep):
    """The points of each in-memory job of a pipe sweep (blocks in point order), at least
    MIN_JOBS jobs when the sweep has that many points."""
    sw = SWEEPS[sweep]
    names = list(sw.points)
    size = job_size(len(names), sw.seeds * sw.steps * KINEMATIC_RUN_STEP_SECONDS)
    return [names[a:b] for a, b in chunk_slices(len(names), size)]


def kinematic_run(sweep):
    """The run options of a pipe sweep's points (lga.studies.pipe.PointRun fields)."""
    sw = SWEEPS[sweep]
    return {
        "steps": sw.steps,
        "seeds": sw.seeds,
        "master_seed": config["master_seed"],
        "flux_every": FLUX_EVERY,
        "record_every": sw.record_every,
        "quiet_steps": sw.quiet_steps,
        "precision_bits": sw.precision_bits,
    }


def kinematic_tables(sweep):
    files = {
        "runs": f"results/sweeps/{sweep}/kinematic_runs.parquet",
        "stats": f"results/sweeps/{sweep}/kinematic.parquet",
    }
    if sweep == KINEMATIC_SWEEPS["density"]:
        files["fit"] = f"results/sweeps/{sweep}/flux_fit.parquet"
        files["compare"] = f"results/sweeps/{sweep}/kinematic_compare.parquet"
    return files


def discharge_tables(sweep):
    files = {
        "stats": f"results/sweeps/{sweep}/discharge.parquet",
        "runs": f"results/sweeps/{sweep}/discharge_runs.parquet",
    }
    if sweep == DISCHARGE_SWEEPS["width"]:
        files["fit"] = f"results/sweeps/{sweep}/beverloo.parquet"
    return files


def discharge_targets():
    targets = []
    for name in present(DISCHARGE_SWEEPS.values()):
        targets += list(discharge_tables(name).values())
    for name in present(KINEMATIC_SWEEPS.values()):
        targets += list(kinematic_tables(name).values())
    for fig in beyond_figures():
        targets += [f"results/figures/{fig}.png", f"results/figures/{fig}.pdf"]
    return targets


def sweep_choice(names):
    return "|".join(present(names)) or "no_sweep"


def sweep_axes(wildcards):
    return list(SWEEPS[wildcards.sweep].axes)


def sweep_points(wildcards):
    return list(SWEEPS[wildcards.sweep].points)


# ---- avalanches and clog times in the recirculating steady state ----------------------------

# The flat-bottomed silo's avalanche sweep, beside the funnel's (config `figures/fig19`).
AVALANCHE_FLAT = "clog_avalanches_flat"


def steady_tables(sweep):
    return [
        f"results/sweeps/{sweep}/{name}.parquet"
        for name in ("avalanche_records", "avalanche_sizes", "avalanche_size_laws")
    ]


def steady_targets():
    """Fig. 21 and its tables, when the funnel (fig19), the flat silo and the fresh-fill
    clog times (fig15) are all there."""
    if not {"fig19", "fig15"} <= set(FIGURES) or AVALANCHE_FLAT not in SWEEPS:
        return []
    tables = steady_tables(FIGURES["fig19"][0]) + steady_tables(AVALANCHE_FLAT)
    return tables + ["results/figures/fig21.png", "results/figures/fig21.pdf"]


# ---- jamming and density waves in one container ---------------------------------------------

# the fill-density scan, the scan of landing and g at one fill, the scan of p at one fill
INTERPLAY_SWEEPS = {
    "density": "interplay",
    "params": "interplay_params",
    "p": "interplay_p",
}
# The interplay sweeps are simulated and measured by interplay_point alone (rules/interplay.smk):
# they are taken out of SWEEPS, as the adaptive sweeps are, so that simulate.smk and
# all_targets() do not run every point a second time for a summary that nothing reads.
INTERPLAY = {
    name: SWEEPS.pop(name) for name in INTERPLAY_SWEEPS.values() if name in SWEEPS
}
# The onset of clogging: fill scans against landing and g, and against p (simulated by
# simulate.smk for their clog records); their runs are pooled per (landing, g, p).
INTERPLAY_RHOC = "interplay_rhoc"
INTERPLAY_RHOC_SWEEPS = [INTERPLAY_RHOC, "interplay_rhoc_p"]
# How each run of the interplay sweeps is measured (lga.studies.interplay): config
# `studies/interplay/measure`, whose schema says what each setting means.
INTERPLAY_MEASURE = config["studies"]["interplay"]["measure"]
# The free pipe's measured wave speed at g 0.2, landing 0.3 (Fig. 20): the reference of the
# compaction front in Fig. 24.
PIPE_WAVE_SPEED = config["studies"]["interplay"]["pipe_wave_speed"]


def interplay_present():
    """The interplay sweeps that exist, in the order of INTERPLAY_SWEEPS."""
    return [name for name in INTERPLAY_SWEEPS.values() if name in INTERPLAY]


def interplay_rhoc_present():
    return [name for name in INTERPLAY_RHOC_SWEEPS if name in SWEEPS]


def interplay_choice():
    return "|".join(interplay_present()) or "no_sweep"


def interplay_tables(sweep):
    return {
        "runs": f"results/sweeps/{sweep}/interplay_runs.parquet",
        "stats": f"results/sweeps/{sweep}/interplay.parquet",
        "profiles": f"results/sweeps/{sweep}/interplay_profiles.parquet",
    }


def interplay_rhoc_table():
    return f"results/sweeps/{INTERPLAY_RHOC}/interplay_rhoc.parquet"


def interplay_point_files(name):
    """One kind of point file (interplay_runs, _events, _profiles) of every interplay point,
    sweep by sweep."""
    return [
        f"results/sweeps/{sweep}/{point}/{name}.parquet"
        for sweep in interplay_present()
        for point in INTERPLAY[sweep].points
    ]


def interplay_table_outputs():
    """Every interplay table: the sweeps' (rule interplay_table) and rho_c (interplay_rhoc)."""
    out = [path for s in interplay_present() for path in interplay_tables(s).values()]
    if INTERPLAY_RHOC in SWEEPS:
        out.append(interplay_rhoc_table())
    return out


def interplay_rhoc_runs():
    """(sweep, point, all parameter values) of every point of the rho_c sweeps."""
    return [
        [sweep, point, SWEEPS[sweep].params(point)]
        for sweep in interplay_rhoc_present()
        for point in SWEEPS[sweep].points
    ]


def interplay_targets():
    """Fig. 24 and its tables, when the three interplay sweeps and the rho_c sweep are there."""
    if set(INTERPLAY_SWEEPS.values()) - set(INTERPLAY) or INTERPLAY_RHOC not in SWEEPS:
        return []
    return interplay_table_outputs() + [
        "results/figures/fig24.png",
        "results/figures/fig24.pdf",
    ]


# ---- reserved sweep names -------------------------------------------------------------------

# The sweep names the rules above treat specially (config/README.md, "Reserved sweep names"),
# with what that treatment needs: a sweep of such a name that does not fit is refused here,
# naming its file, instead of failing at job time or never running (lga.sweeps.spec.check_reserved).
_HOPPER = {"scene": "hopper", "outputs": ["trace"]}
_PIPE = {"scene": "pipe"}
_MEASURED = {"scene": "jam", "group": [*INTERPLAY_SWEEPS.values(), INTERPLAY_RHOC]}
RESERVED_SWEEPS = {
    **{
        name: {
            **_HOPPER,
            "use": f"measures its discharge ({role}, Fig. 16) from the trace",
        }
        for role, name in DISCHARGE_SWEEPS.items()
    },
    **{
        name: {
            **_PIPE,
            "use": f"measures the pipe's flux and waves in memory ({role}, Figs. 17, 18, 20)",
        }
        for role, name in KINEMATIC_SWEEPS.items()
    },
    **{
        name: {**_MEASURED, "use": f"measures it in memory for Fig. 24 ({role} scan)"}
        for role, name in INTERPLAY_SWEEPS.items()
    },
    **{
        name: {
            "scene": "jam",
            "outputs": ["avalanches"],
            "use": "pools its clog records for Fig. 24's rho_c",
        }
        for name in INTERPLAY_RHOC_SWEEPS
    },
    AVALANCHE_FLAT: {
        "scene": "jam",
        "outputs": ["avalanches"],
        "use": "compares its avalanches with the funnel's (Fig. 21)",
    },
}
RESERVED_SWEEPS[DISCHARGE_SWEEPS["width"]]["axes"] = ["outlet_width"]
RESERVED_SWEEPS[KINEMATIC_SWEEPS["density"]]["axes"] = ["density"]
try:
    check_reserved({**SWEEPS, **ADAPTIVE, **INTERPLAY}, RESERVED_SWEEPS)
except SweepError as err:
    raise WorkflowError(str(err)) from None
for _name in sorted(MEASURED_IN_MEMORY & set(SWEEPS)):
    if set(SWEEPS[_name].outputs) - {"summary"}:
        raise WorkflowError(
            f"sweep file {SWEEPS[_name].file}: key 'outputs': "
            f"{SWEEPS[_name].outputs}; a pipe sweep measured in memory writes only [summary]"
        )
