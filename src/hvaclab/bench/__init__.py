"""Benchmarks: KPIs of a run, and the comparison of controllers on one plant and weather."""

from hvaclab.bench.kpis import KPI_UNITS, kpis

__all__ = ["KPI_UNITS", "kpis"]
