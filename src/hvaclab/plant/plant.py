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
import pandas as pd

from hvaclab.errors import CommandError, ConfigError
from hvaclab.observation import Observation
from hvaclab.plant import kernel, packing, reference
from hvaclab.plant.heat_pump import HeatPumpParams, command_to_speed, fan_power, speed_to_command
from hvaclab.plant.house import HouseNetwork, HouseParams, house_network, solar_gains
from hvaclab.plant.performance_map import PerformanceMap, performance_map
from hvaclab.plant.result import PlantResult, count_grid_exits
from hvaclab.plant.state import PlantState
from hvaclab.psychro import rel_hum
from hvaclab.weather import tirana_2023_07

#: Longest plant step accepted. [s]
DT_MAX = 600.0
#: Weights of the air and the surface (star) node in the operative temperature (ISO 13790,
#: annex C, eq. C.12: theta_op = 0.3 theta_air + 0.7 theta_s). [-]
OPERATIVE_AIR, OPERATIVE_SURFACE = 0.3, 0.7


def fan_heat_to_room(speed_rps, params: HeatPumpParams) -> np.ndarray:
    """
    Heat the indoor fan releases into the room air [W].

    Its electrical power while the compressor runs (cubic in the air flow, which is linear in speed
    from its minimum fraction).

    Parameters
    ----------
    speed_rps : array
        Compressor speed, 0 when off. [rps]
    params : HeatPumpParams
    """
    speed = np.asarray(speed_rps, dtype=float)
    slope = (1.0 - params.airflow_min_fraction) / (params.speed_max - params.speed_min)
    flow = params.airflow_min_fraction + slope * np.clip(
        speed - params.speed_min, 0.0, 1.0 / slope
    )
    return np.where(speed > 0.0, params.power_fan_in * flow * flow * flow, 0.0)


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
        Initial indoor state (default: 26 °C air and mass, outdoor humidity).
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
        self.map: PerformanceMap = performance_map(
            self.heat_pump.cycle, pressure=float(np.mean(self._boundary["pressure"]))
        )
        self._interp = self.map.loop_interpolator()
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
        self._boundary = {
            "temp_out": sample["temp_out"],
            "hum_ratio_out": sample["hum_ratio_out"],
            "pressure": sample["pressure"],
            "power_solar": solar,
            "power_internal": internal,
            "phi": phi,
        }
        forced = self._bd @ phi  # the house update's part that does not depend on the unit
        # Per-step arrays (the compiled loop's inputs); the reference loop takes them as lists.
        self._steps = (
            np.ascontiguousarray(forced[0], dtype=float),
            np.ascontiguousarray(forced[1], dtype=float),
            np.ascontiguousarray(sample["temp_out"], dtype=float),
            np.ascontiguousarray(sample["hum_ratio_out"], dtype=float),
        )
        self._step_lists: tuple[list[float], ...] | None = None

    def _prepare_kernel(self):
        """The compiled loop's inputs (:mod:`hvaclab.plant.packing`)."""
        par = packing.loop_parameters(
            self.heat_pump, self.house, self.network, self.dt, self._ad, self._bd
        )
        grid, table, self._kernel_temperatures = packing.map_tables(self.map)
        self._kernel_inputs = (par, *self._steps, *grid, table)
        self._held = (np.empty(1), np.empty(1))  # an advance's command and its speed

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
        n = self.n_steps
        self._log_array = np.zeros((len(packing.LOG_NAMES), n))
        self._log = dict(zip(packing.LOG_NAMES, self._log_array, strict=True))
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
            the last stop, the starts and what the last observation showed (power, command).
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
            by an override such as the gradient rule really sent).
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
        )

    def step(self, command: float) -> Observation:
        """Advance one plant step with ``command`` held; returns the new observation."""
        return self.advance(command, self.dt)

    def advance(self, command: float, duration: float) -> Observation:
        """
        Advance by ``duration`` (rounded to whole steps, at least one) with ``command`` held.

        Parameters
        ----------
        command : float
            Compressor command in [0, 1]. [-]
        duration : float
            Time to advance. [s]

        Returns
        -------
        dict
            The observation at the end (see :meth:`observe`).
        """
        u = check_command(command)
        if not (isinstance(duration, int | float) and 0.0 < duration < math.inf):
            raise ConfigError(f"duration {duration!r} s must be a positive number")
        n = min(max(1, round(duration / self.dt)), self.n_steps - self.k)
        if self.fast:  # one command held: converted once, passed as one value
            held, target = self._held
            held[0], target[0] = u, command_to_speed(u, self.heat_pump)
            self._simulate_fast(held, target, n)
        else:
            self._simulate_reference([u] * n)
        return self.observe()

    def run(self, commands, *, partial: bool = False) -> PlantResult:
        """
        Simulate the whole period from the initial state with given commands.

        Parameters
        ----------
        commands : float or array-like
            One command held throughout, or one per plant step (``n_steps`` values). [-]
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
        self._simulate(values.tolist())
        return self.result()

    def _simulate(self, commands: list[float]) -> None:
        """The time loop: the compiled one, or the pure-Python reference."""
        if self.fast:
            self._simulate_fast(commands)
        else:
            self._simulate_reference(commands)

    def _simulate_fast(self, commands, targets=None, n: int | None = None) -> None:
        """The compiled loop (:func:`hvaclab.plant.kernel.run_steps`) on the same state.

        ``targets``, the commands' speeds, are computed here unless given; ``n`` steps of one held
        command if ``commands`` holds one value.
        """
        values = np.asarray(commands, dtype=float)
        n = values.size if n is None else n
        if targets is None:
            targets = np.atleast_1d(command_to_speed(values, self.heat_pump)).astype(float)
        qs, ql, mc, qc = self._lags
        state = np.array(
            [*self._x, self._speed, qs, ql, mc, qc, self._last_stop, float(self._starts)]
        )
        k = kernel.run_steps(
            self.k, n, values, targets, state, *self._kernel_inputs, self._log_array
        )
        ta, tm, w, speed, qs, ql, mc, qc, last_stop, starts = state.tolist()
        self._x = [ta, tm, w]
        self._speed = speed
        self._lags = [qs, ql, mc, qc]
        self._last_stop, self._starts = last_stop, int(starts)
        self.k = int(k)
        self._after_steps()

    def _after_steps(self) -> None:
        """What an observation needs from the last step simulated."""
        k, hp, log = self.k, self.heat_pump, self._log
        if k > 0:
            self._last_command = float(log["command"][k - 1])
            speed, fan_out = float(log["speed_rps"][k - 1]), float(log["fan_out_fraction"][k - 1])
            fans = fan_power(speed, hp, fan_out)
            self._last_power_elec = float(log["power_comp"][k - 1]) + fans + hp.power_controls

    def _simulate_reference(self, commands: list[float]) -> None:
        """The pure-Python loop (:func:`hvaclab.plant.reference.run_steps`) on the same state."""
        hp = self.heat_pump
        if self._step_lists is None:  # pure-Python floats for the reference loop
            self._step_lists = tuple(values.tolist() for values in self._steps)
        if len(commands) <= 64:  # an advance: a few held commands, scalar conversions
            targets = [command_to_speed(float(u), hp) for u in commands]
        else:
            targets = np.atleast_1d(command_to_speed(np.asarray(commands), hp)).tolist()
        state = [*self._x, self._speed, *self._lags, self._last_stop, self._starts]
        k = reference.run_steps(
            self.k,
            commands,
            targets,
            state,
            heat_pump=hp,
            house=self.house,
            network=self.network,
            dt=self.dt,
            ad=self._ad,
            bd=self._bd,
            steps=self._step_lists,
            interp=self._interp,
            log=self._log_array,
        )
        ta, tm, w, speed, qs, ql, mc, qc, last_stop, starts = state
        self._x = [ta, tm, w]
        self._speed = speed
        self._lags = [qs, ql, mc, qc]
        self._last_stop, self._starts = last_stop, int(starts)
        self.k = k
        self._after_steps()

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
        if not (isinstance(start, int) and 0 <= start <= self.k):
            raise ConfigError(f"trace start {start!r} is outside 0..{self.k}")
        hp, k = self.heat_pump, self.k
        log = self._log
        temp = np.array([*log["temp_in"][start:k], self._x[0]])
        speed = np.asarray(log["speed_rps"][start:k])
        fans = fan_power(speed, hp, np.asarray(log["fan_out_fraction"][start:k]))
        power = np.asarray(log["power_comp"][start:k]) + fans + hp.power_controls
        return {"temp_in": temp, "power_elec": np.asarray(power, dtype=float)}

    # -- results --------------------------------------------------------------------------

    def result(self) -> PlantResult:
        """
        The run so far as a :class:`~hvaclab.plant.result.PlantResult`.

        The time series of the simulated steps.

        Raises
        ------
        ConfigError
            If no step has been simulated yet.
        """
        n = self.k
        if n == 0:
            raise ConfigError("no plant step has been simulated yet")
        hp, net = self.heat_pump, self.network
        log = {name: np.asarray(values[:n]) for name, values in self._log.items()}
        b = {name: value[..., :n] for name, value in self._boundary.items()}
        speed_rps = log["speed_rps"]
        running = speed_rps > 0.0
        # The indoor fan's heat reaches the room air (a sensible gain while running).
        power_fan_in = fan_heat_to_room(speed_rps, hp)
        # Step-average house temperatures (exact), for the envelope flows.
        phi = b["phi"].copy()
        phi[2] = phi[2] - log["power_sens"] + power_fan_in
        x = np.stack([log["temp_in"], log["temp_mass"]])
        x_mean = self._am @ x + self._bm @ phi
        _, _, c_s = net.continuous()
        temp_surface = c_s[:2] @ x_mean + c_s[2:] @ phi
        temp_out = b["temp_out"]
        envelope = (
            net.h_ve * (temp_out - x_mean[0])
            + net.h_win * (temp_out - temp_surface)
            + net.h_em * (temp_out - x_mean[1])
            + net.h_eg * (self.house.temp_ground - x_mean[1])
        )
        # Gains as the nodes receive them: ISO 13790's split sends a share of the radiant
        # gains (h_win / (9.1 A_t)) straight back out through the glazing.
        gains = b["phi"][2] + b["phi"][3] + b["phi"][4] + power_fan_in
        power_house = envelope + gains
        power_fans = fan_power(speed_rps, hp, log["fan_out_fraction"])
        power_controls = np.full(n, hp.power_controls)
        power_elec = log["power_comp"] + power_fans + power_controls
        power_cool = log["power_sens"] + log["power_lat"]
        points = (
            speed_rps[running],
            log["temp_in"][running],
            temp_out[running],
            log["hum_ratio_in"][running],
        )
        temp_evap, temp_cond = np.full(n, np.nan), np.full(n, np.nan)
        if self.fast:
            grid = self._kernel_inputs[5:8]
            at = kernel.interpolate_points(*points, *grid, self._kernel_temperatures)
            temp_evap[running], temp_cond[running] = at[:, 0], at[:, 1]
        else:
            both = self.map.interpolate(*points, quantities=("temp_evap", "temp_cond"))
            temp_evap[running], temp_cond[running] = both["temp_evap"], both["temp_cond"]
        with np.errstate(invalid="ignore", divide="ignore"):
            cop = np.where(running, power_cool / power_elec, np.nan)
        # Operative temperature: 0.3 air + 0.7 surface (star) node (ISO 13790, eq. C.12).
        temp_surface_start = c_s[:2] @ x + c_s[2:] @ phi
        frame = pd.DataFrame(
            {
                "command": log["command"],
                "speed": speed_to_command(speed_rps, hp),
                "speed_rps": speed_rps,
                "running": running.astype(int),
                "temp_in": log["temp_in"],
                "temp_op": OPERATIVE_AIR * log["temp_in"] + OPERATIVE_SURFACE * temp_surface_start,
                "temp_mass": log["temp_mass"],
                "hum_ratio_in": log["hum_ratio_in"],
                "rel_hum_in": 100.0 * rel_hum(log["temp_in"], log["hum_ratio_in"], b["pressure"]),
                "temp_out": temp_out,
                "hum_ratio_out": b["hum_ratio_out"],
                "power_elec": power_elec,
                "power_comp": log["power_comp"],
                "power_fans": power_fans,
                "power_fan_in": power_fan_in,
                "power_controls": power_controls,
                "power_cool": power_cool,
                "power_sens": log["power_sens"],
                "power_lat": log["power_lat"],
                "power_cond": log["power_cond"],
                "power_house": power_house,
                "power_solar": b["power_solar"],
                "power_internal": b["power_internal"],
                "cond_rate": log["cond_rate"],
                "cop": cop,
                "temp_evap": temp_evap,
                "temp_cond": temp_cond,
            },
            index=pd.Index(np.arange(n) * self.dt, name="time"),
            copy=False,  # one block per column: a season's columns are not copied together
        )
        qs, ql, _, qc = self._lags
        hp_ = self.heat_pump
        final = {
            "temp_in": self._x[0],
            "temp_mass": self._x[1],
            "hum_ratio_in": self._x[2],
            "stored_cold_evap": hp_.tau_evap * (qs + ql),
            "stored_heat_cond": hp_.tau_cond * qc,
            "compressor_starts": self._starts,
        }
        grid_exits = count_grid_exits(self.map, frame[running])
        return PlantResult(
            timeseries=frame,
            dt=self.dt,
            final=final,
            house=self.house,
            heat_pump=self.heat_pump,
            network=net,
            weather_name=self.weather.name,
            start=self.weather.start,
            grid_exits=grid_exits,
        )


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
