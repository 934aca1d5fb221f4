"""Run replicas of one scene point: seeds, initial placement, the engine, per-run summaries.

Everything here returns NumPy arrays and plain dicts; :mod:`lga.io` writes them as Parquet.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field

import numpy as np

from . import __version__
from .engine import Output, Probabilities, simulate
from .observables import (
    ensemble_entropy,
    equilibrium_occupancy,
    expected_entropy,
    row_density,
)
from .scenes import ParameterError, build, get_scene, initial_cells, resolve, settled_cells

DEFAULT_BITS = 16


def canonical(params: dict) -> str:
    """Canonical JSON of resolved parameters (sorted keys, floats as repr)."""
    return json.dumps(params, sort_keys=True, separators=(",", ":"))


#: parameters added after the first release, with the value that means "as before": left out
#: of the seed key at that value, so that runs of the earlier model keep their streams bit for bit
_ADDED_LATER = {"landing": 0.0, "fill_mode": "random"}


def seed_sequence(master_seed: int, scene: str, params: dict, replicate: int):
    """The replicate's ``SeedSequence``: from the master seed, the scene, its parameters and the
    replicate number, so every sweep point and replicate has its own independent stream."""
    key = {k: v for k, v in params.items() if not (k in _ADDED_LATER and v == _ADDED_LATER[k])}
    digest = hashlib.sha256(f"{scene}|{canonical(key)}".encode()).digest()
    words = [int.from_bytes(digest[i : i + 4], "little") for i in range(0, 16, 4)]
    return np.random.SeedSequence(entropy=int(master_seed), spawn_key=(*words, int(replicate)))


@dataclass
class RunOptions:
    steps: int
    seeds: list[int]
    master_seed: int = 0
    bits: int = DEFAULT_BITS
    record_every: int = 1
    snap_every: int = 0
    entropy: bool = False
    spacetime: bool = False
    quiet_steps: int = 500
    threads: int = 1
    progress: bool = False

    def check(self) -> None:
        if not isinstance(self.steps, int) or self.steps < 1:
            raise ParameterError(f"steps={self.steps!r}: must be int in [1, inf]")
        if not self.seeds:
            raise ParameterError("seeds: must name at least one replicate")
        if any(s < 0 for s in self.seeds) or len(set(self.seeds)) != len(self.seeds):
            raise ParameterError(f"seeds={self.seeds!r}: must be distinct ints >= 0")
        if not 1 <= self.bits <= 32:
            raise ParameterError(f"precision_bits={self.bits}: must be int in [1, 32]")
        for name in ("record_every", "snap_every", "quiet_steps"):
            if getattr(self, name) < 0:
                raise ParameterError(f"{name}={getattr(self, name)}: must be int in [0, inf]")
        if self.threads < 1:
            raise ParameterError(f"threads={self.threads}: must be int in [1, inf]")
        if self.master_seed < 0:
            raise ParameterError(f"master_seed={self.master_seed}: must be int in [0, inf]")


@dataclass
class Result:
    """All that one batch of replicas produced."""

    scene: str
    params: dict
    options: RunOptions
    output: Output
    fluid_cells: int
    fluid_per_row: np.ndarray
    meta: dict = field(default_factory=dict)

    @property
    def seeds(self) -> np.ndarray:
        return np.asarray(self.options.seeds, dtype=np.int64)

    def trace(self) -> dict[str, np.ndarray]:
        """Columns seed, step, outflow, particles, moving (one row per seed and record)."""
        o = self.output
        cols = {k: [] for k in ("seed", "step", "outflow", "particles", "moving")}
        for j, seed in enumerate(self.seeds):
            n = int(o.n_rec[j])
            cols["seed"].append(np.full(n, seed, dtype=np.int64))
            cols["step"].append(o.rec_step[j, :n])
            cols["outflow"].append(o.rec_out[j, :n])
            cols["particles"].append(o.rec_part[j, :n])
            cols["moving"].append(o.rec_mov[j, :n])
        return {k: np.concatenate(v).astype(np.int64) for k, v in cols.items()}

    def summary(self) -> dict[str, np.ndarray]:
        """One row per seed: counts, flow rate, jammed, last exit, stop step."""
        o = self.output
        steps = self.options.steps
        final = o.initial - o.exits
        quiet = self.options.quiet_steps
        jammed = (final > 0) & (steps - o.last_exit >= quiet)
        return {
            "seed": self.seeds,
            "steps": np.full(len(self.seeds), steps, dtype=np.int64),
            "stop_step": o.stop_step.astype(np.int64),
            "initial_particles": o.initial.astype(np.int64),
            "final_particles": final.astype(np.int64),
            "exits": o.exits.astype(np.int64),
            "flow_rate": o.exits / float(steps),
            "last_exit_step": o.last_exit.astype(np.int64),
            "jammed": jammed,
        }

    def entropy(self) -> dict[str, np.ndarray]:
        """Ensemble entropy per recorded step with its equilibrium expectation (Fig. 7)."""
        o = self.output
        if o.occupancy is None:
            raise ValueError("run without occupancy records (entropy=True)")
        h, hb = ensemble_entropy(o.occupancy)
        runs = len(self.seeds)
        n = int(np.round(o.initial.mean()))
        q = equilibrium_occupancy(n, self.fluid_cells)
        e, eb = expected_entropy(q, runs, self.fluid_cells)
        t = len(h)
        return {
            "step": o.occ_steps.astype(np.int64),
            "runs": np.full(t, runs, dtype=np.int64),
            "entropy": h,
            "binary_entropy": hb,
            "expected_entropy": np.full(t, e),
            "expected_binary_entropy": np.full(t, eb),
        }

    def spacetime(self) -> dict[str, np.ndarray]:
        """Density of every row at every step for each seed (Fig. 11)."""
        o = self.output
        if o.rows is None:
            raise ValueError("run without row records (spacetime=True)")
        R, T, H = o.rows.shape
        dens = row_density(o.rows, self.fluid_per_row)
        return {
            "seed": np.repeat(self.seeds, T * H),
            "step": np.tile(np.repeat(o.rows_steps, H), R),
            "row": np.tile(np.arange(H, dtype=np.int64), R * T),
            "density": dens.reshape(-1).astype(np.float64),
        }


def run_scene(scene: str, overrides: dict | None, options: RunOptions) -> Result:
    """Resolve parameters, place particles for every seed, run them, return the result."""
    params = resolve(scene, overrides)
    options.check()
    geometry = build(scene, params)
    cells = []
    states = []
    for rep in options.seeds:
        ss = seed_sequence(options.master_seed, scene, params, rep)
        kernel_seed, placement_seed = ss.spawn(2)
        states.append(kernel_seed.generate_state(1, np.uint64)[0])
        place = settled_cells if params.get("fill_mode") == "settled" else initial_cells
        cells.append(place(geometry, params["density"], np.random.default_rng(placement_seed)))
    probs = Probabilities(params["g"], params["p"], params["mu"], params["wall_roughness"],
                          options.bits, params["landing"])  # fmt: skip
    out = simulate(
        geometry,
        np.stack(cells),
        np.array(states, dtype=np.uint64),
        options.steps,
        probs,
        friction=params["friction"],
        record_every=options.record_every,
        snap_every=options.snap_every,
        occ_every=1 if options.entropy else 0,
        rows_every=1 if options.spacetime else 0,
        threads=options.threads,
        progress=options.progress,
    )
    meta = {
        "scene": scene,
        "params": params,
        "seeds": [int(s) for s in options.seeds],
        "master_seed": int(options.master_seed),
        "steps": int(options.steps),
        "precision_bits": int(options.bits),
        "realised": probs.realised(),
        "record_every": int(options.record_every),
        "quiet_steps": int(options.quiet_steps),
        "version": __version__,
        "description": get_scene(scene).description,
    }
    return Result(scene, params, options, out, geometry.n_fluid,
                  geometry.fluid.sum(axis=1), meta)  # fmt: skip
