r"""
The plant: house, heat pump and weather stepped together at a fixed time step.

One step of length ``dt`` (default 10 s) holds the compressor command and the weather (taken at
the step's midpoint) and advances, in order:

1. the compressor: the command becomes a target speed
   (:func:`~hvaclab.plant.heat_pump.command_to_speed`); a stopped compressor restarts at
   minimum speed once its anti-short-cycle delay has passed, a running one ramps toward the
   target at ``speed_ramp``;
2. the refrigerant cycle's steady state at that speed and the current room and outdoor air,
   from the performance map;
3. the coils: delivered sensible and latent cooling and the condenser's rejection follow the
   steady state through first-order lags (``tau_evap``, ``tau_cond``: coil metal and charge).
   The lag's deficit is cold (or heat) stored in the coil. When the compressor stops, the
   pressures equalise through the expansion device and hot refrigerant from the condenser
   destroys the evaporator's stored cold: that is the cycling loss, and it makes a start cost
   about ``tau_evap`` seconds of full capacity;
4. the house (exact zero-order-hold step of its linear RC network) and its moisture balance.

Each logged row describes the step that starts at its time: states at the start of the step,
flows averaged over the step. Energy balances therefore close exactly, with the refrigerant
side's stored energy and the house's stored heat accounted for
(:meth:`~hvaclab.plant.result.PlantResult.energy_balance`).
"""

from __future__ import annotations

import math

import numpy as np

from hvaclab.errors import CommandError, ConfigError
from hvaclab.observation import Observation
from hvaclab.plant import kernel, packing, reference
from hvaclab.plant.heat_pump import (
    HeatPumpParams,
    command_to_speed,
    crankcase_power,
    fan_power,
    speed_to_command,
)
from hvaclab.plant.house import HouseNetwork, HouseParams, house_network, solar_gains
from hvaclab.plant.performance_map import PerformanceMap, performance_map
from hvaclab.plant.result import PlantResult
from hvaclab.plant.series import plant_result
from hvaclab.plant.state import MODES, PlantState
from hvaclab.psychro import hum_ratio_sat
from hvaclab.weather import tirana_2023_07

#: Longest plant step accepted. [s]
DT_MAX = 600.0


def check_command(u) -> float:
    """Validate one compressor command: a finite number in [0, 1] (:class:`CommandError`)."""
    try:
        value = float(u)
    except (TypeError, ValueError):
        raise CommandError(f"compressor command {u!r} is not a number") from None
    if not (0.0 <= value <= 1.0):  # also rejects NaN
        raise CommandError(f"compressor command {value} is outside [0, 1]")
    return value


def check_commands(commands) -> np.ndarray:
    """
    Validate a series of compressor commands.

    Parameters
    ----------
    commands : array-like
        Commands in [0, 1]. [-]

    Returns
    -------
    ndarray of float

    Raises
    ------
    CommandError
        If a command is not a finite number in [0, 1] (the first bad one is named).
    """
    try:
        values = np.asarray(commands, dtype=float).ravel()
    except (TypeError, ValueError):
        shown = repr(commands) if len(repr(commands)) < 60 else type(commands).__name__
        raise CommandError(f"compressor commands must be numbers in [0, 1], got {shown}") from None
    bad = ~((values >= 0.0) & (values <= 1.0))
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise CommandError(f"compressor command {values[i]} at step {i} is outside [0, 1]")
    return values


def mode_code(mode, params: HeatPumpParams) -> float:
    """
    The loop's code of a mode (0 cooling, 1 heating), checked against the unit.

    Raises
    ------
    ConfigError
        For a mode that is not ``"cool"`` or ``"heat"``, or heating on a cooling-only unit.
    """
    if mode not in MODES:
        raise ConfigError(f"mode {mode!r} is unknown; expected one of {MODES} (or 'off')")
    if mode == "heat" and not params.reversible:
        raise ConfigError("mode 'heat' needs a reversible unit; this one only cools")
    return float(MODES.index(mode))


class Plant:
    """
    House, heat pump and weather, stepped at ``dt`` with a compressor command.

    Parameters
    ----------
    house : HouseParams, optional
        The house (default: the default 120 m2 house).
    heat_pump : HeatPumpParams, optional
        The unit (default: the default 8 kW-class R410A unit).
    weather : hvaclab.weather.Weather, optional
        The period to simulate (default: the bundled ``tirana-2023-07``).
    dt : float, default 10
        Plant step. [s]
    initial : PlantState, optional
        Initial state (default: 26 °C air and mass, outdoor humidity, the unit off in cooling
        mode).
    fast : bool, optional
        Step with the compiled time loop (:mod:`hvaclab.plant.kernel`, numba) or, if False,
        with the pure-Python reference loop; by default the compiled one where numba is
        installed. Both give the same trajectory to 1e-9.

    Examples
    --------
    >>> plant = Plant()
    >>> result = plant.run(0.6)              # constant command over the whole period
    >>> result.summary()["energy_elec"]      # kWh  # doctest: +SKIP

    A controller drives it step by step::

        obs = plant.reset()
        while not plant.done:
            obs = plant.advance(controller(obs), duration=60.0)
        result = plant.result()
    """

    def __init__(
        self,
        house: HouseParams | None = None,
        heat_pump: HeatPumpParams | None = None,
        weather=None,
        *,
        dt: float = 10.0,
        initial: PlantState | None = None,
        fast: bool | None = None,
    ):

        if isinstance(dt, bool) or not isinstance(dt, int | float) or not 0.0 < dt <= DT_MAX:
            raise ConfigError(f"dt = {dt!r} s is outside (0, {DT_MAX:g}] s")
        self.house = house if house is not None else HouseParams()
        self.heat_pump = heat_pump if heat_pump is not None else HeatPumpParams()
        self.weather = weather if weather is not None else tirana_2023_07()
        self.dt = float(dt)
        self.n_steps = math.floor(self.weather.duration / self.dt + 1e-9)
        if self.n_steps < 1:
            raise ConfigError(
                f"dt = {dt} s is longer than the weather period ({self.weather.duration:g} s)"
            )
        self.network: HouseNetwork = house_network(self.house)
        self._ad, self._bd, self._am, self._bm = self.network.discretise(self.dt)
        self._prepare_boundary()
        self._pressure = float(np.mean(self._boundary["pressure"]))
        self.map: PerformanceMap = performance_map(self.heat_pump.cycle, pressure=self._pressure)
        self._interp = self.map.loop_interpolator()
        # The heating maps (clean and frosted outdoor coil), built when the unit first heats.
        self.heating_maps: tuple[PerformanceMap, PerformanceMap] | None = None
        self._heat_interps: tuple = (None, None)
        if fast and not kernel.AVAILABLE:
            raise ConfigError("fast=True needs numba, which is not installed")
        self.fast = kernel.AVAILABLE if fast is None else bool(fast)
        if self.fast:
            self._prepare_kernel()
        self.reset(initial)

    # -- set-up ---------------------------------------------------------------------------

    def _prepare_boundary(self):
        """Weather and gains at each step's midpoint, and their fixed share of the house update."""
        mid = (np.arange(self.n_steps) + 0.5) * self.dt
        sample = self.weather.sample(mid)
        gains = solar_gains(self.house, self.weather, mid)
        # The heating map's fourth axis: relative humidity over liquid water (as the outdoor
        # coil's saturation is taken).
        saturated = hum_ratio_sat(sample["temp_out"], sample["pressure"], over_ice=False)
        rel_hum_out = np.clip(sample["hum_ratio_out"] / saturated, 0.0, 1.0)
        net = self.network
        internal = np.full(self.n_steps, self.house.internal_gains * self.house.floor_area)
        solar = gains["solar_windows"] + gains["solar_opaque"]
        # ISO 13790 annex C: half the internal gains are convective (air node); the rest and
        # the solar gains are split between the surface and the mass nodes.
        radiant = 0.5 * internal + solar
        phi = np.stack(
            [
                sample["temp_out"],
                np.full(self.n_steps, self.house.temp_ground),
                0.5 * internal,
                net.frac_surface * radiant,
                net.frac_mass * radiant,
            ]
        )
        # The boundary the result reads (phi's rows are rebuilt from these where it needs them:
        # a year of phi is 126 MB, :func:`boundary_product`).
        self._boundary = {
            "temp_out": sample["temp_out"],
            "hum_ratio_out": sample["hum_ratio_out"],
            "pressure": sample["pressure"],
            "power_solar": solar,
            "power_internal": internal,
        }
        forced = self._bd @ phi  # the house update's part that does not depend on the unit
        del phi
        # Per-step arrays (the compiled loop's inputs); the reference loop takes them as lists.
        self._steps = (
            np.ascontiguousarray(forced[0], dtype=float),
            np.ascontiguousarray(forced[1], dtype=float),
            np.ascontiguousarray(sample["temp_out"], dtype=float),
            np.ascontiguousarray(sample["hum_ratio_out"], dtype=float),
            np.ascontiguousarray(rel_hum_out, dtype=float),
        )
        self._step_lists: tuple[list[float], ...] | None = None

    def _prepare_kernel(self):
        """The compiled loop's inputs (:mod:`hvaclab.plant.packing`)."""
        par = packing.loop_parameters(
            self.heat_pump, self.house, self.network, self.dt, self._ad, self._bd
        )
        grid, table, self._kernel_temperatures = packing.map_tables(self.map)
        self._kernel_inputs = (par, *self._steps, *grid, table, *self._kernel_heating())
        self._held = (np.empty(1), np.empty(1), np.empty(1))  # an advance's command, speed, mode

    def _kernel_heating(self) -> tuple:
        """The compiled loop's heating inputs: the maps' grid and tables, or placeholders."""
        if self.heating_maps is None:
            grid, table, frosted = packing.empty_heating_tables()
            self._kernel_heat_temperatures = (np.zeros((16, 2)), np.zeros((16, 2)))
            return (*grid, table, frosted)
        grid, table, clean = packing.map_tables(self.heating_maps[0])
        _, frosted, frosted_temperatures = packing.map_tables(self.heating_maps[1])
        self._kernel_heat_temperatures = (clean, frosted_temperatures)  # the result's columns
        return (*grid, table, frosted)

    def _ensure_heating(self) -> None:
        """Build the heating maps the first time the unit heats (they cost a few seconds)."""
        if self.heating_maps is not None:
            return
        cycle = self.heat_pump.cycle
        self.heating_maps = (
            performance_map(cycle, pressure=self._pressure, mode="heat"),
            performance_map(cycle, pressure=self._pressure, mode="heat-frosted"),
        )
        self._heat_interps = tuple(m.loop_interpolator() for m in self.heating_maps)
        if self.fast:
            self._kernel_inputs = (*self._kernel_inputs[:10], *self._kernel_heating())

    def reset(self, initial: PlantState | None = None) -> Observation:
        """
        Return to the start of the period with the unit off.

        Parameters
        ----------
        initial : PlantState, optional
            Initial indoor state; by default the one given to the constructor.

        Returns
        -------
        dict
            The first observation (see :meth:`observe`).
        """
        if initial is not None:
            self.initial = initial
        elif not hasattr(self, "initial") or self.initial is None:
            self.initial = PlantState()
        init = self.initial
        hum = init.hum_ratio_in if init.hum_ratio_in is not None else float(self._steps[3][0])
        self.k = 0
        self._x = [float(init.temp_in), float(init.temp_mass), float(hum)]
        # Refrigerant side: speed, lags (sens, lat, condensate, rejection), stop time (on this
        # plant's clock, which starts at 0).
        self._speed = float(init.speed_rps)
        self._lags = [float(v) for v in init.coil]
        self._last_stop = -float(init.off_time)
        self._starts = int(init.starts)
        self._mode = mode_code(init.mode, self.heat_pump)
        if self._mode == 1.0:
            self._ensure_heating()
        self._frost = float(init.frost_mass)
        self._defrost = [float(v) for v in init.defrost]
        self._defrosts = int(init.defrosts)
        hp = self.heat_pump
        if init.migrated is not None:
            self._migrated = float(init.migrated)
        elif self._speed > 0.0:
            self._migrated = 0.0  # running: pumped back
        else:  # as far as the time off has let it migrate
            self._migrated = -hp.migration_loss * math.expm1(-init.off_time / hp.tau_migration)
        self._water = float(init.coil_water)
        n = self.n_steps
        for name in ("_log_array", "_log", "_log_map"):  # the last run's (a year's: 557 MB) first
            self.__dict__.pop(name, None)
        self._log_array, self._log_map = packing.new_log(n)
        self._log = dict(zip(packing.LOG_NAMES, self._log_array, strict=True))
        self._released = 0  # the log's steps before this one were handed back (release())
        power = init.power_elec
        self._last_power_elec = self.heat_pump.power_controls if power is None else float(power)
        self._last_command = float(init.command)
        return self.observe()

    def state(self) -> PlantState:
        """
        The state now, as a :class:`~hvaclab.plant.state.PlantState`.

        A plant over the weather from now on, reset to it, continues this one exactly (the same
        trajectory and observations as this plant's own continuation, to rounding).

        Returns
        -------
        PlantState
            Indoor air, mass and humidity, compressor speed, the coils' lags, the time since
            the last stop, the starts, frost and defrost, the migrated refrigerant, the water on
            the indoor coil and what the last observation showed (power, command).
        """
        return PlantState(
            temp_in=self._x[0],
            temp_mass=self._x[1],
            hum_ratio_in=self._x[2],
            speed_rps=self._speed,
            coil=(self._lags[0], self._lags[1], self._lags[2], self._lags[3]),
            off_time=self.time - self._last_stop,
            starts=self._starts,
            power_elec=self._last_power_elec,
            command=self._last_command,
            mode=MODES[int(self._mode)],
            frost_mass=self._frost,
            defrost=(self._defrost[0], self._defrost[1], self._defrost[2], self._defrost[3]),
            defrosts=self._defrosts,
            migrated=self._migrated,
            coil_water=self._water,
        )

    # -- stepping -------------------------------------------------------------------------

    @property
    def time(self) -> float:
        """Time since the start of the period [s]."""
        return self.k * self.dt

    @property
    def done(self) -> bool:
        """True once the whole weather period has been simulated."""
        return self.k >= self.n_steps

    def observe(self) -> Observation:
        """
        What a thermostat or controller can measure now.

        Returns
        -------
        Observation
            ``time`` [s], ``temp_in`` [°C], ``hum_ratio_in`` [kg/kg], ``temp_out`` [°C] (at the
            current step), ``power_elec`` [W] (average over the last step), ``speed`` [-]
            (actual speed in command units: 0.23 at 30 rps, 1 at 120 rps), ``running`` (bool),
            ``command`` [-] (the command applied over the last step: what a controller wrapped
            by an override such as the gradient rule really sent), ``mode`` (``"cool"`` or
            ``"heat"``) and ``defrost`` (bool).
        """
        k = min(self.k, self.n_steps - 1)
        return Observation(
            self.time,
            self._x[0],
            self._x[2],
            float(self._steps[2][k]),
            self._last_power_elec,
            float(speed_to_command(self._speed, self.heat_pump)),
            self._speed > 0.0,
            self._last_command,
            MODES[int(self._mode)],
            self._defrost[1] > 0.0,
        )

    @property
    def mode(self) -> str:
        """The unit's mode now, ``"cool"`` or ``"heat"``."""
        return MODES[int(self._mode)]

    def _mode_of(self, mode: str | None) -> tuple[float, bool]:
        """A mode asked for as the loop's code, and whether it means off."""
        if mode is None:
            return self._mode, False
        if mode == "off":
            return self._mode, True
        if mode == "cool":  # the common case, checked once per unit: no lookup
            return 0.0, False
        code = mode_code(mode, self.heat_pump)
        if code == 1.0:
            self._ensure_heating()
        return code, False

    def step(self, command: float, mode: str | None = None) -> Observation:
        """Advance one plant step with ``command`` held; returns the new observation."""
        return self.advance(command, self.dt, mode=mode)

    def advance(self, command: float, duration: float, *, mode: str | None = None) -> Observation:
        """
        Advance by ``duration`` (rounded to whole steps, at least one) with ``command`` held.

        Parameters
        ----------
        command : float
            Compressor command in [0, 1]. [-]
        duration : float
            Time to advance. [s]
        mode : {"cool", "heat", "off"}, optional
            The mode to run in (default: the present one). A change of mode stops a running
            compressor: the four-way valve moves with it stopped, and it restarts in the new
            mode after its anti-short-cycle delay. ``"off"`` holds the unit off whatever the
            command.

        Returns
        -------
        Observation
            The observation at the end (see :meth:`observe`).
        """
        u = check_command(command)
        if not (isinstance(duration, int | float) and 0.0 < duration < math.inf):
            raise ConfigError(f"duration {duration!r} s must be a positive number")
        code, off = self._mode_of(mode)
        n = min(max(1, round(duration / self.dt)), self.n_steps - self.k)
        speed = 0.0 if off else command_to_speed(u, self.heat_pump)
        if self.fast:  # one command held: converted once, passed as one value
            held, target, modes = self._held
            held[0], target[0], modes[0] = u, speed, code
            self._simulate_fast(held, target, n, modes)
        else:
            self._simulate_reference([u] * n, [speed] * n, [code] * n)
        return self.observe()

    def run(self, commands, *, modes=None, partial: bool = False) -> PlantResult:
        """
        Simulate the whole period from the initial state with given commands.

        Parameters
        ----------
        commands : float or array-like
            One command held throughout, or one per plant step (``n_steps`` values). [-]
        modes : str or sequence of str, optional
            The mode, ``"cool"`` or ``"heat"``, throughout or one per command (default: the
            initial state's).
        partial : bool, default False
            Allow fewer commands than plant steps: the run then covers the start of the period
            only (one step per command).

        Returns
        -------
        PlantResult
        """
        values = check_commands(commands)
        if values.size == 1 and not partial:
            values = np.full(self.n_steps, values[0])
        elif partial and 0 < values.size <= self.n_steps:
            pass
        elif values.size != self.n_steps:
            raise CommandError(
                f"got {values.size} commands for {self.n_steps} plant steps of {self.dt:g} s"
            )
        self.reset()
        codes = self._mode_codes(modes, values.size)
        self._simulate(values.tolist(), codes)
        return self.result()

    def _mode_codes(self, modes, n: int) -> np.ndarray:
        """The loop's mode codes for ``n`` commands (``modes``: one mode or one per command)."""
        if modes is None:
            return np.full(n, self._mode)
        if isinstance(modes, str):
            return np.full(n, self._mode_of(modes)[0])
        names = list(modes)
        if len(names) != n:
            raise CommandError(f"got {len(names)} modes for {n} commands")
        table = {name: self._mode_of(name)[0] for name in set(names)}
        return np.array([table[name] for name in names], dtype=float)

    def _simulate(self, commands: list[float], modes: np.ndarray) -> None:
        """The time loop: the compiled one, or the pure-Python reference."""
        if self.fast:
            self._simulate_fast(commands, modes=modes)
        else:
            targets = np.atleast_1d(command_to_speed(np.asarray(commands), self.heat_pump))
            self._simulate_reference(commands, targets.tolist(), modes.tolist())

    def _pack_state(self) -> list[float]:
        """The loop's state vector (:mod:`hvaclab.plant.kernel`'s ``STATE_*`` layout)."""
        return [
            *self._x,
            self._speed,
            *self._lags,
            self._last_stop,
            float(self._starts),
            self._mode,
            self._frost,
            *self._defrost,
            float(self._defrosts),
            self._migrated,
            self._water,
        ]

    def _unpack_state(self, state, k: int) -> None:
        """Take the loop's state vector back after ``k`` steps."""
        values = state.tolist() if isinstance(state, np.ndarray) else [float(v) for v in state]
        self._x = values[0:3]
        self._speed = values[3]
        self._lags = values[4:8]
        self._last_stop, self._starts = values[8], int(values[9])
        self._mode, self._frost = values[10], values[11]
        self._defrost = values[12:16]
        self._defrosts = int(values[16])
        self._migrated, self._water = values[17], values[18]
        self.k = int(k)
        self._after_steps()

    def _simulate_fast(self, commands, targets=None, n: int | None = None, modes=None) -> None:
        """The compiled loop (:func:`hvaclab.plant.kernel.run_steps`) on the same state.

        ``targets``, the commands' speeds, are computed here unless given; ``n`` steps of one held
        command if ``commands`` holds one value; ``modes``, one code per command or one held.
        """
        values = np.asarray(commands, dtype=float)
        n = values.size if n is None else n
        if targets is None:
            targets = np.atleast_1d(command_to_speed(values, self.heat_pump)).astype(float)
        if modes is None:
            modes = np.full(1 if values.size == 1 else values.size, self._mode)
        state = np.array(self._pack_state())
        k = kernel.run_steps(
            self.k,
            n,
            values,
            targets,
            np.asarray(modes, dtype=float),
            state,
            *self._kernel_inputs,
            self._log_array,
        )
        self._unpack_state(state, k)

    def _after_steps(self) -> None:
        """What an observation needs from the last step simulated."""
        k, hp, log = self.k, self.heat_pump, self._log
        if k > 0:
            self._last_command = float(log["command"][k - 1])
            speed, fan_out = float(log["speed_rps"][k - 1]), float(log["fan_out_fraction"][k - 1])
            fans = fan_power(speed, hp, fan_out)
            if speed <= 0.0:  # the indoor fan's delay after a stop
                fans += float(log["power_fan_in"][k - 1])
            if log["defrost"][k - 1] == 1.0:  # the outdoor fan stands still
                fans = float(log["power_fan_in"][k - 1])
            crankcase = crankcase_power(speed, float(self._steps[2][k - 1]), hp)
            self._last_power_elec = (
                float(log["power_comp"][k - 1]) + fans + hp.power_controls + crankcase
            )

    def _simulate_reference(self, commands: list[float], targets: list, modes: list) -> None:
        """The pure-Python loop (:func:`hvaclab.plant.reference.run_steps`) on the same state."""
        hp = self.heat_pump
        if self._step_lists is None:  # pure-Python floats for the reference loop
            self._step_lists = tuple(values.tolist() for values in self._steps)
        state = self._pack_state()
        state[9] = self._starts  # the reference counts starts and defrosts as ints
        state[16] = self._defrosts
        k = reference.run_steps(
            self.k,
            commands,
            targets,
            modes,
            state,
            heat_pump=hp,
            house=self.house,
            network=self.network,
            dt=self.dt,
            ad=self._ad,
            bd=self._bd,
            steps=self._step_lists,
            interp=self._interp,
            interp_heat=self._heat_interps[0],
            interp_frosted=self._heat_interps[1],
            log=self._log_array,
        )
        self._unpack_state(state, k)

    def trace(self, start: int) -> dict[str, np.ndarray]:
        """
        The indoor air temperature and electrical power since step ``start``.

        Without building the time series: what a reward or a per-step KPI needs, cheaply.

        Parameters
        ----------
        start : int
            First plant step, ``0 <= start <= k``. [-]

        Returns
        -------
        dict
            ``temp_in``: the indoor air temperature at the start of each step from ``start``
            and now (``k - start + 1`` values) [°C]; ``power_elec``: the electrical power
            averaged over each of those steps (``k - start`` values), as in
            :attr:`~hvaclab.plant.result.PlantResult.timeseries` [W].
        """
        if not (isinstance(start, int) and self._released <= start <= self.k):
            raise ConfigError(f"trace start {start!r} is outside {self._released}..{self.k}")
        hp, k = self.heat_pump, self.k
        log = self._log
        temp = np.array([*log["temp_in"][start:k], self._x[0]])
        speed = np.asarray(log["speed_rps"][start:k])
        fans = fan_power(speed, hp, np.asarray(log["fan_out_fraction"][start:k]))
        fans = fans + np.where(speed > 0.0, 0.0, log["power_fan_in"][start:k])  # fan delay
        fans = np.where(log["defrost"][start:k] == 1.0, log["power_fan_in"][start:k], fans)
        crankcase = crankcase_power(speed, self._steps[2][start:k], hp)
        power = np.asarray(log["power_comp"][start:k]) + fans + hp.power_controls + crankcase
        return {"temp_in": temp, "power_elec": np.asarray(power, dtype=float)}

    # -- results --------------------------------------------------------------------------

    def result(self, steps: tuple[int, int] | None = None) -> PlantResult:
        """
        The run so far as a :class:`~hvaclab.plant.result.PlantResult`.

        The time series of the simulated steps (:func:`hvaclab.plant.series.plant_result`).

        Parameters
        ----------
        steps : (int, int), optional
            Only the steps ``first <= k < stop`` of the run so far (default: all).

        Raises
        ------
        ConfigError
            If no step has been simulated yet, or the steps asked for are not all simulated
            and held (:meth:`release`).
        """
        if self.k == 0:
            raise ConfigError("no plant step has been simulated yet")
        first, stop = (0, self.k) if steps is None else (int(steps[0]), int(steps[1]))
        if not self._released <= first < stop <= self.k:
            raise ConfigError(
                f"plant steps {first}..{stop} are not all held: the run holds "
                f"{self._released}..{self.k}"
            )
        return plant_result(self, None if steps is None else (first, stop))

    def release(self, before: int) -> None:
        """
        Hand the log of the steps before ``before`` (``0 <= before <= k``) back to the system.

        A long run read part by part (:meth:`result` with ``steps``) needs only the part it
        reads; released steps can no longer be read (:meth:`result` and :meth:`trace` say so).
        """
        if not (isinstance(before, int) and 0 <= before <= self.k):
            raise ConfigError(f"release: step {before!r} is outside 0..{self.k}")
        if before <= self._released:
            return
        packing.release_log(self._log_map, self._log_array.shape, self._released, before)
        self._released = before


def simulate(
    commands=0.6,
    *,
    house: HouseParams | None = None,
    heat_pump: HeatPumpParams | None = None,
    weather=None,
    dt: float = 10.0,
    initial: PlantState | None = None,
) -> PlantResult:
    """
    Simulate the plant open loop (a shortcut for ``Plant(...).run(commands)``).

    Parameters
    ----------
    commands : float or array-like
        A constant command, or one per plant step. [-]
    house, heat_pump, weather, dt, initial
        As for :class:`Plant`.

    Returns
    -------
    PlantResult
    """
    plant = Plant(house, heat_pump, weather, dt=dt, initial=initial)
    return plant.run(commands)
