"""
How much the verdict depends on how comfort is defined and on the end-state correction.

The same benchmark under the study's band and EN 16798-1's categories II and III: each band
sets the set-point controllers' set-points and the MPCs' soft bounds (so it is a run of its
own), and each run is scored on air and on operative temperature, with and without the
end-state correction. The designs are shared: a model does not depend on the band.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import pandas as pd

from hvaclab.bench.benchmark import BenchmarkResult, attributable_discomfort, run_benchmark
from hvaclab.bench.kpis import kpis
from hvaclab.bench.ranking import recommend
from hvaclab.comfort import ComfortBand, comfort_definition
from hvaclab.control import reference_id
from hvaclab.design import Design
from hvaclab.sim.scenario import Scenario

#: The bands compared, by the name of the definition that fixes their limits.
BANDS = ("study", "en16798-1-ii", "en16798-1-iii")
BASES = ("air", "operative")


@dataclass(frozen=True)
class Sensitivity:
    """The savings and discomfort of every controller under every comfort reading."""

    table: pd.DataFrame
    """One row per (band, controller): ``saving_pct`` and ``saving_corrected_pct`` against the
    reference controller [%], ``discomfort_air`` and ``discomfort_operative`` [K h]."""
    recommended: pd.DataFrame
    """One row per (band, basis, corrected): the recommended controller (None when none stays
    within the limit) and the limit over the period [K h]."""
    reference: str
    """The controller the savings are measured against."""


def _band(name: str, basis: str) -> ComfortBand:
    base = comfort_definition(name)
    return dataclasses.replace(base, basis=basis)


def ranking_sensitivity(
    scenario: Scenario | None = None,
    controllers: Sequence[str] | None = None,
    *,
    max_discomfort: float = 0.5,
    designs: dict[str, Design] | None = None,
    progress: Callable[[str], None] | None = None,
    **benchmark_options,
) -> Sensitivity:
    """
    Run the benchmark under each band of :data:`BANDS` and score it on each basis.

    Parameters
    ----------
    scenario, controllers
        As for :func:`~hvaclab.bench.benchmark.run_benchmark` (the scenario's own band is
        replaced by each of :data:`BANDS`).
    max_discomfort : float, default 0.5
        The recommendation's limit per 48 h of period (the ``limit`` column: over the
        period). [K h]
    designs : dict, optional
        Designs to share (for example a benchmark's ``result.designs``); designed once here
        otherwise.
    **benchmark_options
        Passed to :func:`~hvaclab.bench.benchmark.run_benchmark` (settings, workers, ...).

    Returns
    -------
    Sensitivity
    """
    scenario = scenario if scenario is not None else Scenario()
    rows, recs = [], []
    reference = reference_id()
    shared = dict(designs or {})
    for name in BANDS:
        result: BenchmarkResult = run_benchmark(
            scenario.replace(band=_band(name, "air")),
            controllers,
            designs=shared,
            **benchmark_options,
        )
        shared = {**shared, **result.designs}
        reference = reference_id() if reference_id() in result.kpis else next(iter(result.kpis))
        table = result.kpi_table()
        ref = table[reference]
        tests = {cid: result.test_run(cid).plant for cid in table}  # each window sliced once
        scored = {
            basis: {
                cid: kpis(test.timeseries, test.dt, _band(name, basis))
                for cid, test in tests.items()
            }
            for basis in BASES
        }
        free = result.free_floating_run
        free_cold = {
            basis: kpis(free.timeseries, free.dt, _band(name, basis)).discomfort_cold
            if free is not None
            else 0.0
            for basis in BASES
        }
        limit = result.comfort_limit(max_discomfort)
        for cid, row in table.items():
            rows.append(
                {
                    "band": name,
                    "controller": cid,
                    "saving_pct": 100.0 * (1.0 - row["energy_elec"] / ref["energy_elec"]),
                    "saving_corrected_pct": 100.0
                    * (1.0 - row["energy_elec_corrected"] / ref["energy_elec_corrected"]),
                    "discomfort_air": scored["air"][cid].discomfort,
                    "discomfort_operative": scored["operative"][cid].discomfort,
                }
            )
        for basis in BASES:
            for corrected in (False, True):
                view = {
                    cid: {
                        "discomfort": scored[basis][cid].discomfort,
                        "discomfort_attributable": attributable_discomfort(
                            scored[basis][cid].discomfort_hot,
                            scored[basis][cid].discomfort_cold,
                            free_cold[basis],
                        ),
                        "energy_elec": row[
                            "energy_elec_corrected" if corrected else "energy_elec"
                        ],
                    }
                    for cid, row in table.items()
                }
                recs.append(
                    {
                        "band": name,
                        "basis": basis,
                        "corrected": corrected,
                        "recommended": recommend(view, limit),
                        "limit": limit,
                    }
                )
        if progress is not None:
            progress(f"sensitivity ({name})")
    return Sensitivity(
        table=pd.DataFrame(rows).set_index(["band", "controller"]),
        recommended=pd.DataFrame(recs).set_index(["band", "basis", "corrected"]),
        reference=reference,
    )
