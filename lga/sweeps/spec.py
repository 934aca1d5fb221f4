"""Sweeps: one scene, fixed parameters (``set``) and axes whose cartesian product is the points.

The workflow (``workflow/rules/common.smk``) and the benchmarks expand sweeps through this
module, so a point's name, its parameter values and their text on the ``lga run`` command line
are computed in one place:

* :func:`merge`: overrides (config key ``sweep_overrides``) merged onto a sweep file;
* :func:`sweep_schema`: the JSON schema of a sweep file; its scene part (the scenes, which
  parameters each has, their types and ranges) is generated from the tables of
  :mod:`lga.model.scenes`, so a parameter added there is accepted by the workflow as it is by
  ``lga run``;
* :func:`expand`, :func:`load_sweeps`: a checked, expanded :class:`Sweep`.

Point names and the canonical text of values are :mod:`lga.sweeps.points`; how a sweep's points
are split into simulation jobs is :mod:`lga.sweeps.jobs`.

Nothing here simulates; the engine (Numba) is imported only by the memory check of
:func:`check_run`, so that importing this module (the workflow's parse does) stays light.
Checking a sweep against its schema needs ``jsonschema`` and reading files needs ``pyyaml``
(both come with Snakemake); they are imported only when used.

``python -m lga.sweeps.spec [SCHEMA]`` prints the complete sweep schema (scene part included)
as JSON, from the non-scene part in SCHEMA (default ``workflow/schemas/sweep.schema.yaml``).
"""

from __future__ import annotations

import copy
import json
import math
import os
import re
import stat
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from lga.errors import AdaptError, ParameterError, SweepError
from lga.model.scenes import SCENES, resolve, scene_schemas
from lga.options import MAX_SEEDS, OPTION_RANGES, RunOptions, available_memory, check_memory
from lga.sweeps.design import Design, check_block, check_keys
from lga.sweeps.jobs import check_jobs, chunks, points_per_job, wants_manifests
from lga.sweeps.points import NAME_PATTERN, OUTPUT_FILES, expand_points, format_value

# Limits of a sweep file, checked before anything is expanded (docs/reliability.md). A YAML
# file can name a value once and use it many times (anchors and aliases): MAX_YAML_VALUES
# counts every use, so a few hundred bytes cannot stand for billions of values. MAX_POINTS:
# a dry run's time and memory grow with the files it declares, per point (or per chunk with
# manifests, lga.sweeps.jobs.MANIFEST_POINTS); the limit keeps a dry run within a few GB
# (docs/performance.md, "Sweeps of many points").
MAX_FILE_BYTES = 16 * 2**20
MAX_YAML_VALUES = 1_000_000
# Nesting of values (a list in a list ...): a sweep file needs about 4 levels; the loaded data
# is copied and checked by recursive code, which a few thousand levels overflow.
MAX_YAML_DEPTH = 64
MAX_POINTS = 200_000
# A sweep or point name is a folder name and, with ".log", a log's file name.
NAME_MAX = 255 - len(".log")
# Characters of a value quoted in a message.
QUOTE_MAX = 200


def merge(base: Mapping[str, Any], override: Mapping[str, Any]) -> dict[str, Any]:
    """``base`` updated by ``override``, neither changed.

    Mappings (``set``, ``axes``, ``resources``) merge key by key; any other value (a number, a
    list such as an axis) replaces the one in ``base``; ``None`` (YAML ``null``) removes the key.
    """
    out = copy.deepcopy(dict(base))
    for key, value in override.items():
        if value is None:
            out.pop(key, None)
        elif isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


# ---------------------------------------------------------------------------- schema
def sweep_schema(base: Mapping[str, Any]) -> dict[str, Any]:
    """The complete sweep schema: ``base`` (the non-scene part, as in
    ``workflow/schemas/sweep.schema.yaml``) plus the part generated from :mod:`lga.model.scenes` and
    :data:`OUTPUT_FILES`: the ``scene`` names, the ``outputs`` names and, per scene, which
    parameters ``set`` and ``axes`` take with their types, ranges and choices.
    """
    schema = copy.deepcopy(dict(base))
    props = schema["properties"]
    props["scene"] = {**props["scene"], "enum": list(SCENES)}
    props["outputs"] = {**props["outputs"], "items": {"enum": list(OUTPUT_FILES)}}
    defs = schema.setdefault("$defs", {})
    branches = []
    for scene, params in scene_schemas().items():
        names = {"enum": list(params)}
        defs[f"{scene}_set"] = {"type": "object", "propertyNames": names, "properties": params}
        defs[f"{scene}_axes"] = {
            "type": "object",
            "propertyNames": names,
            "properties": {
                # distinct values: checked by lga.sweeps.spec.check_axes once the types are known
                # (jsonschema's uniqueItems compares every pair when it cannot sort them)
                key: {"type": "array", "minItems": 1, "items": fragment}
                for key, fragment in params.items()
            },
        }
        branches.append(
            {
                "if": {"properties": {"scene": {"const": scene}}, "required": ["scene"]},
                "then": {
                    "properties": {
                        "set": {"$ref": f"#/$defs/{scene}_set"},
                        "axes": {"$ref": f"#/$defs/{scene}_axes"},
                    }
                },
            }
        )
    schema["allOf"] = [*schema.get("allOf", []), *branches]
    for key, high in option_maxima().items():
        props[key] = {**props[key], "maximum": high}
    return schema


def option_maxima() -> dict[str, int]:
    """Largest value of each integer run option of a sweep file, as ``lga run`` allows it."""
    keys = ("steps", "record_every", "snapshot_every", "quiet_steps", "precision_bits")
    return {"seeds": MAX_SEEDS, **{key: OPTION_RANGES[key][1] for key in keys}}


def _one_line(text: str, limit: int = QUOTE_MAX) -> str:
    """``text`` on one line, cut to about ``limit`` characters."""
    text = " ".join(str(text).split())
    return text if len(text) <= limit else text[: limit - 5] + " ..."


def _children(node) -> list:
    """The nodes directly inside a composed YAML node (keys and values of a mapping)."""
    value = node.value
    if isinstance(value, list):
        return [part for item in value for part in (item if isinstance(item, tuple) else (item,))]
    return []


def yaml_values(root, limit: int = MAX_YAML_VALUES, depth: int = MAX_YAML_DEPTH) -> int:
    """Number of values (YAML nodes) of a composed document with every alias expanded where it
    is used, as the loaded data would hold them; counted on the node graph, so it costs one
    visit per distinct node whatever the aliases multiply to.

    Raises :class:`SweepError` when the count exceeds ``limit``, values nest more than
    ``depth`` levels deep (counted through aliases too) or an alias refers to a value that
    contains it (a recursive value).
    """
    from yaml.nodes import ScalarNode

    if isinstance(root, ScalarNode):
        return 1
    sizes: dict[int, int] = {}
    heights: dict[int, int] = {}
    open_nodes: set[int] = set()
    stack = [(root, False)]
    while stack:
        node, closing = stack.pop()
        key = id(node)
        if closing:
            open_nodes.discard(key)
            # a scalar is one value wherever it is used (aliases included)
            sizes[key] = 1 + sum(
                1 if isinstance(child, ScalarNode) else sizes[id(child)]
                for child in _children(node)
            )
            if sizes[key] > limit:
                raise SweepError(
                    f"holds more than {limit:,} values once its aliases (*name) are expanded"
                )
            heights[key] = 1 + max(
                (heights.get(id(child), 0) for child in _children(node)), default=0
            )
            if heights[key] > depth:
                raise SweepError(f"values nested more than {depth} levels deep")
            continue
        if key in sizes:
            continue
        if key in open_nodes:
            raise SweepError("an alias (*name) refers to a value that contains it")
        open_nodes.add(key)
        stack.append((node, True))
        stack.extend(
            (child, False)
            for child in _children(node)
            if not isinstance(child, ScalarNode) and id(child) not in sizes
        )
    return sizes[id(root)]


# Integers of a YAML file: at most this many digits (Python's int() refuses more than 4300 with
# a message naming neither file nor key; no sweep or config value needs more than 19).
MAX_INT_DIGITS = 100
_INT_TAG = "tag:yaml.org,2002:int"
_MERGE_TAG = "tag:yaml.org,2002:merge"


def _check_scalar(node, where: str) -> None:
    """Refuse a plain integer YAML 1.1 misreads or Python cannot convert: a leading zero
    (``010`` is octal, 8) and more than :data:`MAX_INT_DIGITS` digits."""
    if node.tag != _INT_TAG or node.style not in (None, ""):  # plain (libyaml says "")
        return
    text, line = node.value, node.start_mark.line + 1
    at = f"key '{where}' (line {line})" if where else f"line {line}"
    digits = sum(ch.isdigit() for ch in text)
    if digits > MAX_INT_DIGITS:
        raise SweepError(
            f"{at}: an integer of {digits:,} digits, more than the {MAX_INT_DIGITS} a value "
            "may have here (integers go up to 2**63 - 1, 19 digits)"
        )
    if re.fullmatch(r"[-+]?0[0-7_]+", text):
        sign = "-" if text.startswith("-") else ""
        decimal = sign + (text.replace("_", "").lstrip("+-").lstrip("0") or "0")
        octal = int(text.replace("_", ""), 8)
        raise SweepError(
            f"{at}: {text} has a leading zero, which YAML reads as an octal number ({octal}); "
            f"write {decimal}, or {octal} if the octal value was meant"
        )


def check_nodes(root) -> None:
    """Refuse what a composed YAML document says that its loaded data would silently lose or
    misread: a mapping key written twice (the last would win; the message names the key and
    both lines) and the integers of :func:`_check_scalar`. Each distinct node is visited once
    (aliases are not followed again), in file order; run after :func:`yaml_values`, which
    bounds the graph."""
    from yaml.nodes import MappingNode, ScalarNode, SequenceNode

    seen: set[int] = set()
    stack = [(root, "")]
    while stack:
        node, where = stack.pop()
        if isinstance(node, ScalarNode):
            _check_scalar(node, where)
            continue
        if id(node) in seen:
            continue
        seen.add(id(node))
        children = []
        if isinstance(node, MappingNode):
            lines: dict[tuple[str, str], int] = {}
            for key, value in node.value:
                if key.tag == _MERGE_TAG:  # '<<: *base': keys merged in, overridden by design
                    children.append((value, where))
                    continue
                if isinstance(key, ScalarNode):
                    _check_scalar(key, where)
                    path = f"{where}/{key.value}" if where else key.value
                    ident = (key.tag, key.value)
                    line = key.start_mark.line + 1
                    if ident in lines:
                        raise SweepError(
                            f"key '{_one_line(path, 80)}' is written twice (lines {lines[ident]} "
                            f"and {line}); YAML keeps only the last: keep one"
                        )
                    lines[ident] = line
                else:
                    path = f"{where}/?"
                children.append((value, path))
        elif isinstance(node, SequenceNode):
            children = [
                (item, f"{where}/{i}" if where else str(i)) for i, item in enumerate(node.value)
            ]
        stack.extend(reversed(children))


_KINDS = {stat.S_IFIFO: "a FIFO (named pipe)", stat.S_IFSOCK: "a socket",
          stat.S_IFCHR: "a character device", stat.S_IFBLK: "a block device"}  # fmt: skip


def read_bytes(path: str | Path, where: str) -> bytes:
    """The bytes of the regular file ``path`` (a symbolic link to one is followed), at most
    :data:`MAX_FILE_BYTES`; :class:`SweepError` starting with ``where`` for a folder, a FIFO,
    a device or a socket (opened without blocking and refused before any read), a larger or
    an unreadable file."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    except IsADirectoryError:
        raise SweepError(f"{where}: is a folder, not a file") from None
    except OSError as err:
        raise SweepError(f"{where}: cannot be read ({err.strerror or err})") from None
    try:
        info = os.fstat(fd)
        if stat.S_ISDIR(info.st_mode):
            raise SweepError(f"{where}: is a folder, not a file")
        if not stat.S_ISREG(info.st_mode):
            kind = _KINDS.get(stat.S_IFMT(info.st_mode), "not a regular file")
            raise SweepError(f"{where}: is {kind}, not a regular file")
        if info.st_size > MAX_FILE_BYTES:
            raise SweepError(f"{where}: {info.st_size:,} bytes, more than {MAX_FILE_BYTES:,} bytes")
        with os.fdopen(fd, "rb", closefd=False) as fh:
            data = fh.read(MAX_FILE_BYTES + 1)
    except OSError as err:
        raise SweepError(f"{where}: cannot be read ({err.strerror or err})") from None
    finally:
        os.close(fd)
    if len(data) > MAX_FILE_BYTES:
        raise SweepError(f"{where}: more than {MAX_FILE_BYTES:,} bytes")
    return data


def read_yaml(path: str | Path, what: str = "YAML file") -> Any:
    """The data of the YAML file ``path`` (``yaml.safe_load``), or :class:`SweepError`: one
    line starting with ``what`` and the path, for a file that is not a regular file (a folder,
    a FIFO, a device), cannot be read, is not UTF-8, is not valid YAML (tags such as
    ``!!python/...`` included), is larger than :data:`MAX_FILE_BYTES`, holds more than
    :data:`MAX_YAML_VALUES` values with its aliases expanded, writes a key twice in one
    mapping or holds an integer YAML misreads (:func:`check_nodes`). The checks come before
    the data is built, so memory stays bounded.
    """
    import yaml

    where = f"{what} {path}"
    data = read_bytes(path, where)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise SweepError(
            f"{where}: not UTF-8 text (byte {err.start} is 0x{data[err.start]:02x})"
        ) from None
    # libyaml's parser when PyYAML has it (much faster on long axes; same nodes, same errors
    # with their line and column), else the pure-Python one
    loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        yaml_values(node)
        check_nodes(node)
        return loader.construct_document(node)
    except SweepError as err:
        raise SweepError(f"{where}: {err}") from None
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        place = f" (line {mark.line + 1}, column {mark.column + 1})" if mark is not None else ""
        problem = getattr(err, "problem", None) or err
        raise SweepError(f"{where}: not valid YAML{place}: {_one_line(problem)}") from None
    except RecursionError:
        raise SweepError(f"{where}: values nested too deeply") from None
    finally:
        loader.dispose()


def check_config_files(paths: Sequence[str | Path]) -> None:
    """The guards of :func:`read_yaml` on the workflow's config files (``configfile:`` and
    ``--configfile``): each file that exists is read as a sweep file is (:class:`SweepError`
    naming it: not a regular file, too large, an alias bomb, too deep, a key written twice, an
    integer with a leading zero or too many digits). The workflow calls it before Snakemake
    loads ``config/config.yaml`` and, for the ``--configfile`` files Snakemake loaded before
    the workflow ran, before their values are used."""
    for path in paths:
        if os.path.lexists(path):
            read_yaml(path, "config file")


def read_schema(path: str | Path) -> dict[str, Any]:
    """:func:`sweep_schema` of the non-scene part in the YAML file ``path``."""
    return sweep_schema(read_yaml(path, "schema file"))


def validate(sweep: dict[str, Any], schema: Mapping[str, Any]) -> None:
    """Check ``sweep`` against ``schema`` and fill in the schema's defaults, in place.

    Raises :class:`SweepError` naming the key (``key 'set/g': 1.2 is greater than ...``), from
    the first error found, as ``snakemake.utils.validate`` reports it.
    """
    from jsonschema import Draft202012Validator, validators

    check_properties = Draft202012Validator.VALIDATORS["properties"]

    def properties_with_defaults(validator, properties, instance, subschema):
        if isinstance(instance, dict):
            for key, prop in properties.items():
                if "default" in prop:
                    instance.setdefault(key, copy.deepcopy(prop["default"]))
        yield from check_properties(validator, properties, instance, subschema)

    filling = validators.extend(Draft202012Validator, {"properties": properties_with_defaults})
    # A long axis of plain numbers that are all certainly valid is checked here, and only its
    # first value by jsonschema (slow per value); any doubt: the whole axis there.
    axes = sweep.get("axes")
    if isinstance(axes, dict):
        sweep["axes"] = {
            key: values[:1] if plainly_valid(schema, sweep.get("scene"), key, values) else values
            for key, values in axes.items()
        }
    try:
        error = next(iter(filling(schema).iter_errors(sweep)), None)
    finally:
        if isinstance(axes, dict):
            sweep["axes"] = axes
    if error is not None:
        where = "/".join(str(part) for part in error.absolute_path)
        message = schema_message(error)
        raise SweepError(f"key '{where}': {message}" if where else message)


def yaml_number(text: str) -> str | None:
    """How to write the number ``text`` so that YAML 1.1 (PyYAML) reads it as a float: a
    decimal point and a signed exponent (``1e-05`` -> ``1.0e-05``, ``1.0e6`` -> ``1.0e+6``);
    None when ``text`` is not a number with an exponent."""
    match = re.fullmatch(r"([-+]?)(\d*)(\.\d*)?(?:[eE]([-+]?)(\d+))?", text.strip())
    if (
        match is None
        or match[5] is None
        or not any(c.isdigit() for c in match[2] + (match[3] or ""))
    ):
        return None
    sign, whole, frac, esign, exp = match.groups()
    mantissa = f"{sign}{whole or '0'}{frac if frac and frac != '.' else '.0'}"
    return f"{mantissa}e{esign or '+'}{exp}"


def _alternative(schema: Any) -> str:
    """One alternative of a ``oneOf`` / ``anyOf``, in words."""
    if not isinstance(schema, Mapping):
        return str(schema)
    if "const" in schema:
        return json.dumps(schema["const"])
    if "enum" in schema:
        return "one of " + ", ".join(json.dumps(v) for v in schema["enum"])
    kind = schema.get("type", "value")
    words = {"integer": "an integer", "number": "a number", "boolean": "true or false",
             "string": "text", "object": "a mapping", "array": "a list"}  # fmt: skip
    text = words.get(kind, str(kind)) if isinstance(kind, str) else " or ".join(map(str, kind))
    bounds = []
    for key, word in (("minimum", ">="), ("exclusiveMinimum", ">"), ("maximum", "<="),
                      ("exclusiveMaximum", "<")):  # fmt: skip
        if key in schema:
            bounds.append(f"{word} {schema[key]}")
    return f"{text} {' and '.join(bounds)}" if bounds else text


def schema_message(error) -> str:
    """The message of a jsonschema error on one line, with what is allowed where jsonschema
    does not say it (``oneOf``/``anyOf``: each alternative) and the way to write a number
    YAML read as text."""
    message = _one_line(error.message)
    if error.validator in ("oneOf", "anyOf") and isinstance(error.validator_value, list):
        allowed = " or ".join(_alternative(sub) for sub in error.validator_value)
        message = f"{_one_line(repr(error.instance))} is not allowed: must be {allowed}"
    elif error.validator == "type" and isinstance(error.instance, str):
        fix = yaml_number(error.instance)
        if fix is not None and fix != error.instance:
            message += (
                f" (YAML reads {_one_line(error.instance, 40)} as text: a number needs a"
                f" decimal point and a signed exponent; write {fix})"
            )
    return message


# Axes shorter than this are left to jsonschema whole.
FAST_AXIS = 64
_PLAIN_KEYS = {"type", "minimum", "maximum", "exclusiveMinimum", "exclusiveMaximum",
               "description", "default"}  # fmt: skip


def plainly_valid(schema: Mapping[str, Any], scene: Any, key: str, values: Any) -> bool:
    """Whether every item of the axis ``values`` is valid under the scene's item schema of
    ``key`` when that schema is only a numeric type and bounds: True only when it certainly
    is (numbers of the type, not flags, within the bounds; integers as ints), False for
    anything else (a short axis, another kind of schema, a doubtful value), which jsonschema
    then checks item by item with its usual message."""
    if not isinstance(values, list) or len(values) < FAST_AXIS or not isinstance(scene, str):
        return False
    try:
        item = schema["$defs"][f"{scene}_axes"]["properties"][key]["items"]
    except (KeyError, TypeError):
        return False
    if not isinstance(item, dict) or not set(item) <= _PLAIN_KEYS:
        return False
    kinds = {"number": (int, float), "integer": (int,)}.get(item.get("type"))
    if kinds is None:
        return False
    low, high = item.get("minimum"), item.get("maximum")
    x_low, x_high = item.get("exclusiveMinimum"), item.get("exclusiveMaximum")
    for v in values:
        if type(v) not in kinds or v != v:  # bools, numpy scalars, text, NaN: jsonschema
            return False
        if (low is not None and not v >= low) or (high is not None and not v <= high):
            return False
        if (x_low is not None and not v > x_low) or (x_high is not None and not v < x_high):
            return False
    return True


# ---------------------------------------------------------------------------- sweeps
@dataclass(frozen=True)
class Sweep:
    """A checked sweep: canonical parameter text, its points and the ``lga run`` options."""

    name: str
    scene: str
    file: str  # the sweep file (or "" for a sweep not read from a file)
    where: str  # "sweep file F" (+ " with config key 'sweep_overrides/NAME'"), for messages
    steps: int
    seeds: int
    fixed: dict[str, str]  # `set` as canonical text, in file order
    axes: dict[str, list[str]]  # axis values as canonical text, axes in file order
    points: dict[str, dict[str, str]]  # point name -> {axis: text}, see expand_points
    outputs: list[str]
    record_every: int
    snapshot_every: int
    quiet_steps: int
    precision_bits: int
    resources: dict[str, int]
    description: str = ""
    cells: int = 0  # cells (H x W) of the sweep's largest grid
    job_points: int | str = "auto"  # key `points_per_job`: a number or "auto"
    manifests: bool | str = "auto"  # key `manifests`: chunk manifests (jobs.manifest_chunks)
    adapt: Design | None = None  # key `adapt` (points are then the slices)

    def params(self, point: str) -> dict[str, str]:
        """Every parameter the sweep gives at ``point`` (fixed first, then the axes), as text."""
        return {**self.fixed, **self.points[point]}


def check_axes(axes: Mapping[str, Sequence[Any]]) -> None:
    """Refuse an axis that lists a value twice (as canonical text: 0.1 and 0.10 are one value),
    in one pass over the values; :class:`SweepError` names the axis and both positions."""
    for key, values in axes.items():
        seen: dict[str, int] = {}
        for index, value in enumerate(values):
            text = format_value(value)
            if text in seen:
                raise SweepError(
                    f"key 'axes/{key}': items {seen[text]} and {index} are the same value "
                    f"{_one_line(text)}; list each value once"
                )
            seen[text] = index


def check_size(axes: Mapping[str, Sequence[Any]]) -> int:
    """The number of points of ``axes`` (the product of their lengths), computed without
    expanding them; :class:`SweepError` when it exceeds :data:`MAX_POINTS`."""
    n = math.prod(len(values) for values in axes.values())
    if n > MAX_POINTS:
        sizes = " x ".join(f"{key} {len(values)}" for key, values in axes.items())
        raise SweepError(
            f"key 'axes': {n:,} points ({sizes}), more than the {MAX_POINTS:,} a sweep may "
            "have; split it into several sweeps or use fewer values"
        )
    return n


def check_name(kind: str, name: str) -> None:
    """A sweep or point name must fit in a file name (:data:`NAME_MAX` characters)."""
    size = len(name.encode())
    if size > NAME_MAX:
        raise SweepError(
            f"{kind} name {_one_line(name, 60)} has {size} characters, more than the "
            f"{NAME_MAX} a folder name may have here; use fewer or shorter values"
        )


def check_run(sweep: Mapping[str, Any], shapes: set[tuple[int, int]], recirculates: bool) -> None:
    """What ``lga run`` checks of a point besides its parameters: avalanche output needs
    ``recirculate``, and the memory of a run (:func:`lga.options.check_memory` on the largest
    grids, against this machine's available memory or the sweep's ``resources: mem_mb``,
    whichever is larger)."""
    outputs = sweep["outputs"]
    if "avalanches" in outputs and not recirculates:
        raise SweepError(
            "key 'outputs': avalanches needs 'set/recirculate: true' at every point "
            "(a parameter of the hopper and jam scenes)"
        )
    options = RunOptions.from_outputs(
        outputs,
        steps=int(sweep["steps"]),
        seeds=list(range(int(sweep["seeds"]))),
        record_every=int(sweep["record_every"]),
        snapshot_every=int(sweep["snapshot_every"]),
    )
    available = available_memory()
    if "mem_mb" in sweep["resources"] and available is not None:
        available = max(available, int(sweep["resources"]["mem_mb"]) * 2**20)
    for H, W in shapes:
        try:
            check_memory(options, H, W, available)
        except ParameterError as err:
            raise SweepError(f"H={H}, W={W}: {err}") from None


def expand(
    raw: Any,
    schema: Mapping[str, Any],
    *,
    name: str | None = None,
    file: str = "",
    where: str = "sweep",
) -> Sweep:
    """Validate ``raw`` (a sweep file's mapping) and expand it into a :class:`Sweep`.

    ``name`` is the default of the key ``name`` (the file name without ``.yaml``). Besides the
    schema, checks what it cannot: a valid name, no parameter both fixed and swept, distinct
    points, and every point through :func:`lga.model.scenes.resolve` (ranges that depend on other
    parameters: ``outlet_width`` against ``W``, an even ``W`` with periodic wrap, a fill the
    particles fit in, ...). Raises :class:`SweepError` starting with ``where``.
    """
    if not isinstance(raw, dict):
        raise SweepError(f"{where}: expected a mapping of sweep keys")
    sweep = copy.deepcopy(raw)
    if isinstance(sweep.get("adapt"), dict):
        try:
            check_keys(sweep["adapt"], where)
        except AdaptError as err:
            raise SweepError(str(err)) from None
    try:
        validate(sweep, schema)
    except SweepError as err:
        raise SweepError(f"{where}: {err}") from None
    sweep_name = sweep.get("name", name)
    if sweep_name is None or not re.fullmatch(NAME_PATTERN, sweep_name):
        raise SweepError(
            f"{where}: the file name is not a valid sweep name; set key 'name' "
            "(letters, digits, underscores)"
        )
    both = sorted(set(sweep["set"]) & set(sweep["axes"]))
    if both:
        raise SweepError(f"{where}: key 'axes/{both[0]}' is also in 'set'; keep one")
    design = adapt_design(sweep, where) if "adapt" in sweep else None
    try:
        check_name("sweep", sweep_name)
        check_axes(sweep["axes"])
        check_size(sweep["axes"])
        points = expand_points(sweep["axes"])
    except SweepError as err:
        raise SweepError(f"{where}: {err}") from None
    fixed = {key: format_value(value) for key, value in sweep["set"].items()}
    # an adaptive sweep's points are its slices: each is checked at both ends of the range
    ends = [{}] if design is None else [{design.axis: format_value(v)} for v in design.ends]
    cells = 0
    shapes: set[tuple[int, int]] = set()
    recirculates = True
    cache: dict = {}  # conversions and fill checks shared by the points (lga.model.scenes.resolve)
    for point, values in points.items():
        try:
            check_name("point", point)
        except SweepError as err:
            raise SweepError(f"{where}: {err}") from None
        for end in ends:
            try:
                params = resolve(sweep["scene"], {**fixed, **values, **end}, cache=cache)
            except ParameterError as err:
                at = f" (key 'adapt/range' at {design.axis}={end[design.axis]})" if end else ""
                raise SweepError(f"{where}: point {point}{at}: {err}") from None
            cells = max(cells, int(params["H"]) * int(params["W"]))
            shapes.add((int(params["H"]), int(params["W"])))
            recirculates = recirculates and bool(params.get("recirculate", False))
    try:
        check_run(sweep, shapes, recirculates)
    except SweepError as err:
        raise SweepError(f"{where}: {err}") from None
    out = Sweep(
        name=sweep_name,
        scene=sweep["scene"],
        file=file,
        where=where,
        steps=int(sweep["steps"]),
        seeds=int(sweep["seeds"]),
        fixed=fixed,
        axes={key: [format_value(v) for v in values] for key, values in sweep["axes"].items()},
        points=points,
        outputs=list(sweep["outputs"]),
        record_every=int(sweep["record_every"]),
        snapshot_every=int(sweep["snapshot_every"]),
        quiet_steps=int(sweep["quiet_steps"]),
        precision_bits=int(sweep["precision_bits"]),
        resources={key: int(value) for key, value in sweep["resources"].items()},
        description=sweep["description"],
        cells=cells,
        job_points=sweep["points_per_job"],
        manifests=sweep.get("manifests", "auto"),
        adapt=design,
    )
    if design is None:  # an adaptive sweep's jobs are its rounds' (lga.sweeps.adapt)
        try:
            check_jobs(out)
        except SweepError as err:
            raise SweepError(f"{where}: {err}") from None
    return out


def adapt_design(sweep: dict[str, Any], where: str) -> Design:
    """The :class:`lga.sweeps.design.Design` of a schema-checked sweep with an ``adapt`` block."""
    try:
        return check_block(sweep, scene_schemas()[sweep["scene"]], where)
    except AdaptError as err:
        raise SweepError(str(err)) from None


def rule_names(sweep: Sweep) -> list[str]:
    """Names of the simulation rules of ``sweep`` in workflow/rules/simulate.smk: one rule
    ``simulate_NAME`` for one point per job, else ``simulate_NAME_chunkI`` per chunk, and for
    a sweep that may run with manifests (:func:`wants_manifests`) also ``simulate_NAME``,
    whose rule then has a ``chunk`` wildcard."""
    if points_per_job(sweep) == 1:
        return [f"simulate_{sweep.name}"]
    names = [f"simulate_{sweep.name}_chunk{i}" for i in range(len(chunks(sweep)))]
    return [f"simulate_{sweep.name}", *names] if wants_manifests(sweep) else names


def check_rule_names(sweeps: Mapping[str, Sweep]) -> None:
    """Refuse two sweeps whose simulation rules would share a name (a sweep ``x`` in chunks has
    ``simulate_x_chunk0``, as has a sweep ``x_chunk0`` with one point per job)."""
    owner: dict[str, Sweep] = {}
    for sweep in sweeps.values():
        for rule in rule_names(sweep):
            if rule in owner:
                other = owner[rule]
                raise SweepError(
                    f"sweep file {sweep.file or sweep.name}: sweep '{sweep.name}' and sweep "
                    f"'{other.name}' ({other.file or 'no file'}) would both make the rule "
                    f"'{rule}'; rename one (key 'name')"
                )
            owner[rule] = sweep


def check_reserved(sweeps: Mapping[str, Sweep], reserved: Mapping[str, Mapping[str, Any]]) -> None:
    """Refuse a sweep whose name the workflow treats specially but which is not what that
    treatment needs, at parse time instead of at job time.

    ``reserved`` maps a sweep name to ``use`` (what the workflow does with it, for the
    message), ``scene``, and optionally ``outputs`` (which it must write), ``axes`` (which it
    must sweep) and ``group`` (names that must all be sweeps too, or it never runs). A
    reserved name cannot be an adaptive sweep. :class:`SweepError` names the file, the name and
    the reason, and says to rename the sweep (key ``name``).
    """
    for name, need in reserved.items():
        sweep = sweeps.get(name)
        if sweep is None:
            continue
        problem = None
        missing_outputs = [k for k in need.get("outputs", ()) if k not in sweep.outputs]
        missing_axes = [k for k in need.get("axes", ()) if k not in sweep.axes]
        group = [k for k in need.get("group", ()) if k != name]
        missing_group = [k for k in group if k not in sweeps]
        if sweep.scene != need["scene"]:
            problem = f"it needs scene {need['scene']}, not {sweep.scene}"
        elif sweep.adapt is not None:
            problem = "it cannot be adaptive (key 'adapt')"
        elif missing_outputs:
            problem = f"it needs key 'outputs' to include {', '.join(missing_outputs)}"
        elif missing_axes:
            problem = f"it needs the axis {', '.join(missing_axes)} (key 'axes')"
        elif missing_group:
            problem = (
                f"it runs only beside the sweeps {', '.join(group)}, and "
                f"{', '.join(missing_group)} missing here, so it would never run"
            )
        if problem:
            raise SweepError(
                f"sweep file {sweep.file or name}: the sweep name '{name}' is reserved: the "
                f"workflow {need['use']}; {problem}. Rename the sweep (key 'name'; reserved "
                "names: config/README.md)"
            )


def load_sweeps(
    folder: str | Path,
    schema: Mapping[str, Any],
    overrides: Mapping[str, Mapping[str, Any]] | None = None,
) -> dict[str, Sweep]:
    """Every sweep of ``folder`` (``*.yaml``, ``*.yml``, in file-name order), by name.

    ``overrides`` maps a sweep name to keys merged onto its file (:func:`merge`) before it is
    checked; an override of a sweep that does not exist is an error.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise SweepError(f"config key 'sweeps_dir': folder '{folder}' does not exist")
    pending = dict(overrides or {})
    sweeps: dict[str, Sweep] = {}
    for path in sorted([*folder.glob("*.yaml"), *folder.glob("*.yml")]):
        raw = read_yaml(path, "sweep file")
        where = f"sweep file {path}"
        if isinstance(raw, dict):
            key = raw.get("name", path.stem)
            override = pending.pop(key, None) if isinstance(key, str) else None
            if override is not None:
                if "name" in override:
                    raise SweepError(
                        f"config key 'sweep_overrides/{key}/name': an override cannot rename "
                        "a sweep (it is found by its name)"
                    )
                raw = merge(raw, override)
                where += f" with config key 'sweep_overrides/{key}'"
        sweep = expand(raw, schema, name=path.stem, file=str(path), where=where)
        if sweep.name in sweeps:
            raise SweepError(
                f"sweep file {path}: duplicate sweep name '{sweep.name}' (key 'name'), "
                f"also used by {sweeps[sweep.name].file}"
            )
        sweeps[sweep.name] = sweep
    check_rule_names(sweeps)
    for key in pending:
        known = ", ".join(sweeps) or "none"
        raise SweepError(
            f"config key 'sweep_overrides/{key}': no sweep '{key}' in {folder} (sweeps: {known})"
        )
    return sweeps


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    path = args[0] if args else "workflow/schemas/sweep.schema.yaml"
    print(json.dumps(read_schema(path), indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
