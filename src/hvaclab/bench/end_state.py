r"""
The end-state correction: what the heat a run leaves in the house is worth, by a run-out.

A controller can end the period with the house warmer than it found it (cooling deferred past
the end) or cooler (cooling done in advance); its energy alone does not show that. Each run's
state at the start of the period and at its end is continued under one common controller, the
reference (PI + hysteresis, with the benchmark's settings for it), over the same weather that
follows the period (:func:`~hvaclab.weather.core.with_runout`), for :data:`RUNOUT_HOURS`: by
then the run-outs have met (their house states agree within :data:`MEET_TOLERANCE`), so the
difference of their energies is what the difference of their states costs, leaks through the
envelope included. Of a run :math:`c` with start state :math:`s_c` and end state
:math:`e_c`, and :math:`E(x)` the run-out's energy from the state :math:`x`,

.. math::

    V_c = E(e_c) - E(s_c), \qquad \Delta E_c = V_c - V_{ref},

the value of what the run stored over the period beyond the reference run, and the corrected
energy is :math:`E_c + \Delta E_c`. With a warm-up each controller starts the period at its own
operating level; a house kept warmer throughout gains less heat, a real saving whose price is
comfort (the discomfort KPIs count it), so only the change over the period is corrected.

The uncertainty is half the difference between this correction and the same run-outs with the
common controller held :data:`SHIFT` lower (its band, or its set-point where the benchmark sets
one): how much the worth of stored heat depends on what the house is held at afterwards; plus
what the run-outs have not settled by their end (their stored heat's difference, at the
run-out's COP).

The rule it replaces priced the heat stored over the period beyond the reference's at the run's
own COP, as if all of it came back as load; the run-outs show that part of it leaks out first
(docs/study-comparison.md gives both rules on the default benchmark).

Where the unit heats, the common controller heats too (the reference in both modes, its bands
the scenario's, held lower both), and stored heat the run-outs leave unsettled is worth less
electricity, not more, where they end heating: it saves heat the unit would have delivered.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any

from hvaclab.bench.kpis import stored_heat
from hvaclab.control import reference_id
from hvaclab.design import build
from hvaclab.plant.plant import Plant
from hvaclab.plant.state import PlantState
from hvaclab.sim.closed_loop import ClosedLoop
from hvaclab.sim.scenario import Scenario
from hvaclab.units import JOULES_PER_KWH
from hvaclab.weather.core import with_runout

__all__ = [
    "COMMON",
    "MEET_TOLERANCE",
    "RUNOUT_HOURS",
    "SHIFT",
    "EndState",
    "RunOut",
    "RunOuts",
    "end_state_corrections",
    "house_state",
]

#: Length of each run-out. The default house's air and mass temperatures agree within 0.001 K
#: after 24 h of PI + hysteresis from the default benchmark's end states. [h]
RUNOUT_HOURS = 24.0
#: The run-outs have met when their air and mass temperatures at the end agree within this. [K]
MEET_TOLERANCE = 0.02
#: How much lower the second run-outs hold the house; their different answer is the
#: uncertainty. [K]
SHIFT = 1.0
#: The two common controllers: the reference as the benchmark runs it, and held lower.
COMMON = ("reference", "held lower")


@dataclass(frozen=True)
class RunOut:
    """One run-out: a house state continued under a common controller."""

    energy: float
    """Electrical energy over the run-out. [kWh]"""
    stored: float
    """Heat in the house at its end (:func:`~hvaclab.bench.kpis.stored_heat`). [kWh]"""
    temp_in: float
    """Air temperature at its end. [°C]"""
    temp_mass: float
    """Mass temperature at its end. [°C]"""
    cop: float
    """Cooling and heat delivered over electricity of the run-out. [-]"""
    heating: bool = False
    """Whether the run-out ended heating (its unsettled stored heat then saves energy)."""


@dataclass(frozen=True)
class EndState:
    """
    The worth of the heat a run stored over the period beyond the reference run's.

    It is cooling the run has deferred past the end (or done in advance), which its energy alone
    does not show; measured by run-outs (module docstring).
    """

    heat_stored: float
    """Change of the heat in the house over the period (end minus start: air and mass, and the
    latent heat of the indoor air's moisture) minus the reference run's change. Positive: the
    run ends warmer, relative to where it started, than the reference. [kWh thermal]"""
    energy_correction: float
    """Its worth in electricity: the run-outs' :math:`V_c - V_{ref}`. [kWh]"""
    energy_corrected: float
    """``energy_elec + energy_correction``. [kWh]"""
    uncertainty: float
    """Half the correction's difference with the common controller held :data:`SHIFT` lower,
    plus what the run-outs left unsettled. [kWh]"""
    reference: str
    """The reference run's controller id."""
    met: bool = True
    """Whether the run-outs' states met within :data:`MEET_TOLERANCE` by their end."""

    def to_dict(self) -> dict[str, float | str | bool]:
        """For ``kpis.json``."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


def house_state(state: Mapping[str, Any]) -> PlantState:
    """
    The house's part of a state, the unit stopped.

    Parameters
    ----------
    state : mapping or row
        ``temp_in``, ``temp_mass`` [°C] and ``hum_ratio_in`` [kg/kg] (a PlantResult's
        ``final``, or a time-series row).

    Returns
    -------
    PlantState
        The unit off, its coils empty (their stored energy, tens of Wh, is left out as
        :func:`~hvaclab.bench.kpis.stored_heat` leaves it out).
    """
    return PlantState(
        float(state["temp_in"]), float(state["temp_mass"]), float(state["hum_ratio_in"])
    )


class RunOuts:
    """
    The run-outs of a scenario: one plant over the weather after the period, two controllers.

    The reference controller as the benchmark runs it (``COMMON[0]``), and the same held
    :data:`SHIFT` lower (``COMMON[1]``).

    Parameters
    ----------
    scenario : Scenario
        Its house, unit, band, step, seed, period and :attr:`~Scenario.warmup_source` (whose
        hours after the period are the run-out's weather when it has them; else the period's
        last day repeated).
    settings : dict, optional
        The benchmark's controller settings, by id (the reference's are the common
        controller's).
    hours : float
        Length of each run-out. [h]

    Notes
    -----
    A run-out is cached by its controller and state: runs that start the period alike (no
    warm-up) share theirs.
    """

    def __init__(
        self,
        scenario: Scenario,
        settings: Mapping[str, Mapping[str, Any]] | None = None,
        hours: float = RUNOUT_HOURS,
    ):
        weather, self.weather_source = with_runout(scenario.weather, hours, scenario.warmup_source)
        self.scenario = scenario
        self.plant = Plant(scenario.house, scenario.heat_pump, weather, dt=scenario.dt)
        own = dict((settings or {}).get(reference_id()) or {})
        context = scenario.build_context()
        setpoint = own.get("setpoint")
        if setpoint is not None:  # a set-point of its own: that, lower
            lower, context_lower = {**own, "setpoint": float(setpoint) - SHIFT}, context
        else:  # the set-point follows the band: the bands, lower
            lower = own
            context_lower = {**context, "band": _lowered(scenario.band)}
            if "heating_band" in context:
                context_lower["heating_band"] = _lowered(scenario.heating_band)
        self.controllers = {
            COMMON[0]: build(reference_id(), self.plant, own, **context)[0],
            COMMON[1]: build(reference_id(), self.plant, lower, **context_lower)[0],
        }
        self._done: dict[tuple[str, PlantState], RunOut] = {}

    def run(self, state: PlantState, controller: str = COMMON[0]) -> RunOut:
        """The run-out of ``state`` under ``controller`` (one of :data:`COMMON`)."""
        key = (controller, state)
        if key not in self._done:
            loop = ClosedLoop(self.plant, self.controllers[controller], None,
                              seed=self.scenario.seed, initial=state)  # fmt: skip
            result = loop.run().plant
            summary = result.summary()
            final = result.final
            energy = float(summary["energy_elec"])
            delivered = float(summary["energy_cool"]) + float(summary.get("energy_heat", 0.0))
            held = stored_heat(final, self.plant.network, self.scenario.house.moisture_capacity)
            self._done[key] = RunOut(
                energy=energy,
                stored=held / JOULES_PER_KWH,
                temp_in=float(final["temp_in"]),
                temp_mass=float(final["temp_mass"]),
                cop=delivered / energy if energy > 0 else math.nan,
                heating=bool(result.timeseries["mode"].to_numpy()[-1] == 1),
            )
        return self._done[key]

    def of_run(self, start: Mapping[str, Any], end: Mapping[str, Any]) -> dict[str, tuple]:
        """
        The run-outs of one run's start and end states under each common controller.

        Parameters
        ----------
        start, end : mapping or row
            The run's house at the start of the period and at its end (:func:`house_state`).

        Returns
        -------
        dict
            ``(start run-out, end run-out)`` by common controller (:data:`COMMON`).
        """
        s, e = house_state(start), house_state(end)
        return {cid: (self.run(s, cid), self.run(e, cid)) for cid in self.controllers}


def _lowered(band):
    """A band :data:`SHIFT` lower (a band of one's own: no name)."""
    return dataclasses.replace(band, lower=band.lower - SHIFT, upper=band.upper - SHIFT, name="")


def end_state_corrections(
    kpi_table: Mapping[str, Any],
    reference: str,
    runouts: Mapping[str, Mapping[str, tuple[RunOut, RunOut]]],
) -> dict[str, EndState]:
    r"""
    Each run's deferred cooling relative to the reference run, and its corrected energy.

    Parameters
    ----------
    kpi_table : dict
        The runs' KPIs (their ``energy_elec`` and ``heat_stored_change``), by controller id.
    reference : str
        The controller id the runs are compared with.
    runouts : dict
        :meth:`RunOuts.of_run` of each run, by controller id.

    Returns
    -------
    dict
        :class:`EndState` by controller id.

    Notes
    -----
    Under each common controller :math:`K`, :math:`V_c = E(e_c) - E(s_c) + (S(e_c) -
    S(s_c)) / COP` with :math:`S` the stored heat at the run-outs' end (what they left
    unsettled, priced at the reference's end run-out's COP; negative where that run-out ends
    heating: the heat left saves heating), and
    :math:`\Delta E_c = V_c - V_{ref}`. The correction is the one under ``COMMON[0]``; the
    uncertainty half its difference from the one under ``COMMON[1]`` plus the unsettled part.
    """
    if reference not in kpi_table or reference not in runouts:
        raise KeyError(f"reference run {reference!r} is not among the runs")
    ref = kpi_table[reference]
    ref_runouts = runouts[reference]
    main = COMMON[0]
    out = {}
    for cid, k in kpi_table.items():
        deltas, unsettled, met = {}, 0.0, True
        for controller, (start, end) in runouts[cid].items():
            ref_start, ref_end = ref_runouts[controller]
            cop = ref_end.cop if math.isfinite(ref_end.cop) and ref_end.cop > 0 else 1.0
            if ref_end.heating:
                cop = -cop  # heat left in the house saves heating
            left = (end.stored - start.stored) - (ref_end.stored - ref_start.stored)
            energy = (end.energy - start.energy) - (ref_end.energy - ref_start.energy)
            deltas[controller] = energy + left / cop
            if controller == main:
                unsettled = abs(left / cop)
                ends = (start, end, ref_start, ref_end)
                met = all(
                    abs(a.temp_in - b.temp_in) <= MEET_TOLERANCE
                    and abs(a.temp_mass - b.temp_mass) <= MEET_TOLERANCE
                    for a in ends
                    for b in ends
                )
        correction = deltas[main]
        spread = max((abs(v - correction) for v in deltas.values()), default=0.0) / 2.0
        heat = k.heat_stored_change - ref.heat_stored_change
        out[cid] = EndState(
            heat_stored=heat if math.isfinite(heat) else 0.0,
            energy_correction=correction,
            energy_corrected=k.energy_elec + correction,
            uncertainty=spread + unsettled,
            reference=reference,
            met=met,
        )
    return out
