"""A run figure drawn on the figure of an earlier run is the file a new figure gives."""

from __future__ import annotations

import dataclasses

import pytest

from hvaclab.comfort import ComfortBand
from hvaclab.report import figures as fig


@pytest.fixture(scope="module")
def runs(short_plant):
    """Two different runs of the short plant, and a shorter one (no envelope)."""
    return [short_plant.run(0.5), short_plant.run(0.8), short_plant.run(0.3).since(9 * 3600.0)]


@pytest.mark.parametrize("band", [None, ComfortBand(24.0, 27.0)])
def test_a_reused_figure_is_a_new_figure_byte_for_byte(runs, band, tmp_path):
    fig._RUN_FIGURES.clear()
    for k, run in enumerate([*runs, runs[0]]):
        reused = tmp_path / f"reused-{k}.png"
        fresh = tmp_path / f"fresh-{k}.png"
        fig.save_run_figure(run, reused, band=band, title=f"run {k}")
        fig.save_figure(fig.plot_plant_run(run, band=band, title=f"run {k}"), fresh)
        assert reused.read_bytes() == fresh.read_bytes(), k
    assert len(fig._RUN_FIGURES) == 2  # a layout per length class (envelope or not)
    fig._RUN_FIGURES.clear()


def test_the_figures_differ_where_the_runs_do(runs, tmp_path):
    fig._RUN_FIGURES.clear()
    fig.save_run_figure(runs[0], tmp_path / "a.png", title="x")
    fig.save_run_figure(runs[1], tmp_path / "b.png", title="x")
    assert (tmp_path / "a.png").read_bytes() != (tmp_path / "b.png").read_bytes()
    fig._RUN_FIGURES.clear()


def test_a_run_in_another_time_zone_gets_its_own_clock_label(runs, tmp_path):
    fig._RUN_FIGURES.clear()
    here = runs[0]
    there = dataclasses.replace(here, start=here.start.tz_convert("America/Chicago"))
    fig.save_run_figure(here, tmp_path / "here.png", title="x")
    fig.save_run_figure(there, tmp_path / "reused.png", title="x")
    fig.save_figure(fig.plot_plant_run(there, title="x"), tmp_path / "fresh.png")
    assert (tmp_path / "reused.png").read_bytes() == (tmp_path / "fresh.png").read_bytes()
    assert len(fig._RUN_FIGURES) == 2
    fig._RUN_FIGURES.clear()
