"""
The design stage: the one place that runs experiments on a plant on a controller's behalf.

Each function takes the plant the controller will run on and returns what the controller is
built from, as python-control's ``lqr(sys, Q, R)`` returns gains that a second call turns into
a controller::

    from hvaclab import design
    from hvaclab.control import make

    model = design.mpc_model(plant)                       # StateSpaceModel of this plant
    mpc = make("mpc", design=model, band=band)            # its smallest command: the model's
    gains = design.tune_pi(plant)                         # PIGains
    pi = make("pi-hysteresis", **gains.settings(), command_min=plant.heat_pump.command_min)

:func:`build` is the one way a registered controller is built for a plant: it runs the design
its spec names (``spec.design``) once per plant (cached by :func:`plant_fingerprint`), builds
the controller from it with the unit's smallest running command, and returns both::

    controller, used = design.build("mpc", plant, band=band)
    used.plant["hash"] == plant_fingerprint(plant)["hash"]     # designed on this plant
"""

from __future__ import annotations

from hvaclab.control.economic import EconomicModels
from hvaclab.design.builder import build, cached_design, clear_design_cache
from hvaclab.design.experiments import identification, run_excitation
from hvaclab.design.models import ECONOMIC_INPUTS, N_EXPERIMENTS, economic_models, mpc_model
from hvaclab.design.pi import PIGains, fit_fopdt, simc_pi, step_response, tune_pi
from hvaclab.design.records import (
    DESIGNS,
    JOINT_DESIGNS,
    Design,
    design,
    model_file_design,
    register_design,
)
from hvaclab.design.seasons import auto_modes, check_season, season_plant
from hvaclab.design.year_models import economic_year_models
from hvaclab.plant.fingerprint import plant_fingerprint

__all__ = [
    "DESIGNS",
    "ECONOMIC_INPUTS",
    "JOINT_DESIGNS",
    "N_EXPERIMENTS",
    "Design",
    "EconomicModels",
    "PIGains",
    "auto_modes",
    "build",
    "cached_design",
    "check_season",
    "clear_design_cache",
    "design",
    "economic_models",
    "economic_year_models",
    "fit_fopdt",
    "identification",
    "model_file_design",
    "mpc_model",
    "plant_fingerprint",
    "register_design",
    "run_excitation",
    "season_plant",
    "simc_pi",
    "step_response",
    "tune_pi",
]
