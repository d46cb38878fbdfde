"""
The registry of controllers: one :class:`ControllerSpec` per id.

Each spec says how to build the controller and what it needs.

Model-based controllers name a *design* (``spec.design``): the function of
:mod:`hvaclab.design` that runs experiments on a plant and returns the model the controller is
built from. Building such a controller without that result is an error, never a silent
fallback to another plant's model::

    from hvaclab import design
    from hvaclab.control import make

    model = design.mpc_model(plant)               # identified on this plant
    controller = make("mpc", design=model, band=band, command_min=unit.command_min)

Callers (benchmark, sweeps, the service, the CLI) read the spec instead of comparing ids:
``spec.design`` tells what to design once per plant, ``spec.uses`` which of the run's context
(comfort band, the unit's smallest command) the controller takes, ``spec.forecast`` whether
forecast errors matter to it, ``spec.study`` whether it is one of the study's six.
"""

from __future__ import annotations

import importlib
import importlib.metadata
import inspect
import threading
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from hvaclab.errors import ConfigError

if TYPE_CHECKING:
    from hvaclab.control.base import Controller

#: Context a controller may take from the run, besides its own settings: the comfort band,
#: the unit's smallest running command, what the home minimises
#: (:class:`~hvaclab.home.objective.Objective`) and the mode it cools or heats in (a controller
#: whose build takes ``mode`` can heat).
CONTEXT = ("band", "command_min", "objective", "mode")


@dataclass(frozen=True)
class ControllerSpec:
    """How to build one registered controller, and what it needs."""

    id: str
    """Controller id, e.g. ``"mpc-gradient"``."""
    build: Callable[..., Controller]
    """``build(design_result, **settings)`` when :attr:`design` is set, else
    ``build(**settings)``; its keyword parameters are the valid settings."""
    design: str | None = None
    """Name of the design function in :data:`hvaclab.design.DESIGNS` whose result the
    controller is built from (``"mpc_model"``, ``"economic_models"``); None: model-free."""
    forecast: bool = False
    """Whether it reads the weather forecast (sweeps vary forecast errors only for these)."""
    study: bool = False
    """One of the study's six controllers."""
    role: str | None = None
    """``"reference"``: savings are measured against it and BOPTEST's service runs it as the
    baseline (the study's PI + hysteresis); ``"thermostat"``: the plain thermostat the study
    compares everything with (On-Off); None otherwise. One controller per role."""
    cost: float = 1.0
    """Run time relative to a PI (sweeps submit costly cases first). [-]"""
    study_table_4: tuple[float, float, float] | None = None
    """The study's Table 4 for this controller: mean electrical power [kW], mean indoor
    temperature [°C], mean cooling [kW] (seed section 6)."""
    summary: str = ""
    """One line for ``hvaclab simulate --list`` and the docs."""
    settings: tuple[str, ...] = ()
    """Valid setting names; empty: the build function's keyword parameters."""
    validate: Callable[[Mapping[str, Any]], None] | None = None
    """Checks the settings' values without building the controller (so that a bad value is an
    error before any design runs); None: the build checks them."""
    extra: bool = False
    """One of the controllers for price-, PV- and grid-aware control: the benchmark runs it by
    default when the scenario has a home (a tariff, PV, a battery), and on request otherwise,
    so that the study's comparison keeps its controllers."""

    def __post_init__(self) -> None:
        if not isinstance(self.id, str) or not self.id:
            raise ConfigError("a controller spec needs a non-empty id")
        if not callable(self.build):
            raise ConfigError(f"controller {self.id!r}: build must be callable")
        if not self.settings:
            names = _keyword_names(self.build, self.design is not None)
            object.__setattr__(self, "settings", names)

    @property
    def uses(self) -> frozenset[str]:
        """Which of the run's context (:data:`CONTEXT`) it takes.

        ``"band"`` (the comfort band), ``"command_min"`` (the unit's smallest running command),
        ``"objective"`` (what the home minimises) and ``"mode"`` (``"cool"`` or ``"heat"``: a
        controller that takes it can heat).
        """
        return frozenset(c for c in CONTEXT if c in self.settings)


def _keyword_names(build: Callable[..., Controller], takes_design: bool) -> tuple[str, ...]:
    params = list(inspect.signature(build).parameters.values())
    if takes_design:
        params = params[1:]
    kinds = (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)
    return tuple(p.name for p in params if p.kind in kinds)


_REGISTRY: dict[str, ControllerSpec] = {}

#: The module whose import registers the built-in controllers.
BUILTINS = "hvaclab.control.library"
#: What the registry has loaded: the built-ins (first, so that they come first in
#: :func:`registered`) and the installed packages' entry points (on the first question).
_LOADED = {"builtins": False, "plugins": False}
_LOADING = threading.RLock()


def _load_builtins() -> None:
    """Register the built-in controllers, once (before any other registration)."""
    if _LOADED["builtins"]:
        return
    with _LOADING:
        if _LOADED["builtins"]:
            return
        _LOADED["builtins"] = True  # first: the library's own register() calls come back here
        try:
            importlib.import_module(BUILTINS)
        except BaseException:
            _LOADED["builtins"] = False
            raise


def _load_all() -> None:
    """The built-ins, then the installed packages' controllers (entry points), once.

    Resolved on the registry's first question rather than when :mod:`hvaclab.control` is
    imported: a plugin module that imports hvaclab.control first (as its tests do) is then
    fully imported when its entry point is loaded, with no circular import.
    """
    _load_builtins()
    if _LOADED["plugins"]:
        return
    with _LOADING:
        if _LOADED["plugins"]:
            return
        _LOADED["plugins"] = True  # first: a plugin that asks the registry does not recurse
        load_plugins()


def register(spec: ControllerSpec) -> ControllerSpec:
    """Register a controller spec under its id (``hvaclab simulate --controller ID``)."""
    if not isinstance(spec, ControllerSpec):
        raise ConfigError("register() takes a ControllerSpec")
    _load_builtins()
    _REGISTRY[spec.id] = spec
    return spec


#: Entry-point group through which installed packages register their controllers.
PLUGIN_GROUP = "hvaclab.controllers"


def load_plugins() -> list[str]:
    """
    Register the controllers of installed packages.

    Each entry point of the ``hvaclab.controllers`` group names a function that registers one or
    more :class:`ControllerSpec` (a package declares it in its ``pyproject.toml``, see
    docs/custom-controller.md). The registry calls it on its first question
    (:func:`registered`, :func:`spec`, ...) in every process, so the command line and Dask
    workers see the same controllers as Python code, whatever was imported first.

    Returns
    -------
    list of str
        The entry points loaded. One that fails to load is skipped with a warning naming it.
    """
    loaded = []
    for point in importlib.metadata.entry_points(group=PLUGIN_GROUP):
        try:
            target = point.load()
            if callable(target):
                target()
        except Exception as exc:  # a broken plugin must not break hvaclab
            warnings.warn(
                f"controller plugin {point.name!r} ({point.value}) failed to load: {exc}",
                RuntimeWarning,
                stacklevel=2,
            )
            continue
        loaded.append(point.name)
    return loaded


def unregister(controller_id: str) -> None:
    """Remove a registered controller (a test's clean-up)."""
    _load_all()
    if _REGISTRY.pop(controller_id, None) is None:
        raise ConfigError(f"controller {controller_id!r} is not registered")


def registered() -> tuple[str, ...]:
    """Ids of all registered controllers, in registration order.

    The built-ins first, then the others in the order they were registered (the installed
    packages' on the registry's first question).
    """
    _load_all()
    return tuple(_REGISTRY)


def spec(controller_id: str) -> ControllerSpec:
    """
    The spec of a registered controller.

    Raises
    ------
    ConfigError
        For an unknown id; the message lists the known ones.
    """
    ids = registered()  # loads the built-ins and the plugins
    if controller_id not in _REGISTRY:
        raise ConfigError(
            f"unknown controller {controller_id!r}; expected one of {', '.join(ids)}"
        )
    return _REGISTRY[controller_id]


def specs(ids: tuple[str, ...] | None = None) -> tuple[ControllerSpec, ...]:
    """The specs of ``ids`` (default: every registered controller)."""
    return tuple(spec(i) for i in (registered() if ids is None else ids))


def study_ids() -> tuple[str, ...]:
    """The study's six controllers, in the study's order."""
    return tuple(s.id for s in specs() if s.study)


def role_id(role: str) -> str:
    """The id of the controller with a role (``"reference"``, ``"thermostat"``)."""
    for s in specs():
        if s.role == role:
            return s.id
    raise ConfigError(f"no registered controller has the role {role!r}")


def reference_id() -> str:
    """The reference controller (savings are measured against it; the service's baseline)."""
    return role_id("reference")


#: Where a run's context is set, for every controller at once.
CONTEXT_SECTIONS = {
    "band": "[comfort]", "command_min": "[heat_pump]", "objective": "[home] or --objective",
    "mode": "[changeover] modes",
}  # fmt: skip
#: The smallest running command :func:`check_settings` builds a model-free controller with to
#: check its own settings, before the run's unit is known (any value in (0, 1) would do). [-]
CHECK_COMMAND_MIN = 0.5


def check_settings(controller_id: str, settings: Mapping[str, Any]) -> None:
    """
    Check a controller's setting names: an unknown one is a :class:`ConfigError`.

    The error lists the valid ones. The run's context (:data:`CONTEXT`: the comfort band, the
    unit's smallest command) is not a controller's setting: it is set once for the run
    (:data:`CONTEXT_SECTIONS`).
    """
    given = sorted(set(settings) & set(CONTEXT))
    if given:
        where = ", ".join(f"{name} in {CONTEXT_SECTIONS[name]}" for name in given)
        raise ConfigError(
            f"controller {controller_id!r}: {', '.join(given)} is the run's, not a "
            f"controller's setting; set {where}"
        )
    s = spec(controller_id)
    unknown = sorted(set(settings) - set(s.settings))
    if unknown:
        raise ConfigError(
            f"controller {controller_id!r}: unknown setting(s) {unknown}; "
            f"expected some of {sorted(set(s.settings) - set(CONTEXT))}"
        )
    if s.validate is not None:
        try:
            s.validate(settings)
        except TypeError as exc:  # a value of the wrong kind for a settings field
            raise ConfigError(f"controller {controller_id!r}: {exc}") from None
    elif s.design is None and settings:
        # A model-free controller is cheap to build: building it checks the values now,
        # before any design or run (a bad value is then an error before any work). The run's
        # smallest command is not known here: a stand-in lets the build check the rest (the
        # run's build checks the unit's).
        stand_in = {"command_min": CHECK_COMMAND_MIN} if "command_min" in s.uses else {}
        try:
            s.build(**settings, **stand_in)
        except TypeError as exc:
            raise ConfigError(f"controller {controller_id!r}: {exc}") from None
        except ConfigError as exc:
            raise ConfigError(f"controller {controller_id!r}: {exc}") from None


def make(
    controller_id: str,
    *,
    design: Any = None,
    band: Any = None,
    command_min: float | None = None,
    objective: Any = None,
    mode: str | None = None,
    **settings: Any,
) -> Controller:
    """
    A new controller by id.

    Parameters
    ----------
    controller_id : str
        A registered id (:func:`registered`).
    design : optional
        What the controller's design returned (``spec.design``), e.g. the
        :class:`~hvaclab.model.StateSpaceModel` of :func:`hvaclab.design.mpc_model`; required
        for a model-based controller, refused for a model-free one.
    band : ComfortBand, optional
        The run's comfort band, for controllers that use one (ignored by the others).
    command_min : float, optional
        The unit's smallest running command, for controllers that modulate (ignored by the
        others); a model-free one that modulates needs it, a model-based one takes its
        model's when it is not given (:func:`hvaclab.design.build` passes the plant's). [-]
    objective : Objective, optional
        What the home minimises, for the grid-aware controllers (ignored by the others).
    mode : {"cool", "heat"}, optional
        The mode it runs the unit in, for controllers that take one (default: theirs, cooling).
    **settings
        The controller's own settings (``spec.settings``); they win over the context.

    Raises
    ------
    ConfigError
        For an unknown id, a missing or unexpected design, an unknown or bad setting, or no
        smallest running command for a controller that needs one.
    """
    s = spec(controller_id)
    check_settings(controller_id, settings)
    if s.design is not None and design is None:
        raise ConfigError(
            f"controller {controller_id!r} needs a model designed on the plant it will run on: "
            f"hvaclab.design.{s.design}(plant), passed as design="
        )
    if s.design is None and design is not None:
        raise ConfigError(f"controller {controller_id!r} is model-free; it takes no design")
    context = {"band": band, "command_min": command_min, "objective": objective, "mode": mode}
    for name in s.uses:
        if context[name] is not None:
            settings.setdefault(name, context[name])
    try:
        return s.build(design, **settings) if s.design is not None else s.build(**settings)
    except TypeError as exc:
        # A build function that forwards **settings to a class: its unknown keyword, not a bug.
        if "unexpected keyword argument" not in str(exc):
            raise
        raise ConfigError(f"controller {controller_id!r}: {exc}") from None
