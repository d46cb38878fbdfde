"""
Table 3 and Fig. 15: the MPC
============================

The study's MPC follows MATLAB's standard cost on the identified state-space model: sampling
600 s, prediction horizon 5, control horizon 1, weights 0.7 (output), 10 (manipulated variable)
and 0.15 (its rate), command limits [0.23, 1], full preview of the outdoor temperature.
In hvaclab it is :class:`~hvaclab.control.mpc.MPC`, registered as ``mpc``; the model it is built
from is identified on the plant it will run on (:func:`hvaclab.design.models.mpc_model`: a PRBS
excitation, the ARX order search, the chosen structure in state space).

The run below uses the benchmark's conditions; :func:`hvaclab.bench.benchmark.run_benchmark`
runs all the controllers at once (Table 4).
"""

import pandas as pd

from hvaclab import Scenario, run_case
from hvaclab.control import spec

# The benchmark's conditions (:class:`hvaclab.Scenario`'s defaults): the bundled 48 h after
# a 24 h warm-up with the same controller (the profile's first day repeated), perfect
# forecast, the study's comfort band (24-27 °C). :func:`hvaclab.run_case` builds the
# controller for the scenario's plant (its model identified on it), runs and scores it.
scenario = Scenario()
case = run_case(scenario, "mpc")
model = case.design.result  # the model it was built from: identified on the plant

# %%
# Table 3: the controller's effective settings (its defaults are the study's).

settings = case.settings
table_3 = {
    "sampling period [s]": "sample_time",
    "prediction horizon [samples]": "prediction_horizon",
    "control horizon [samples]": "control_horizon",
    "output-tracking weight": "weight_output",
    "manipulated-variable weight": "weight_mv",
    "manipulated-rate weight": "weight_mv_rate",
    "command min": "mv_min",
    "command max": "mv_max",
}
pd.Series({label: settings[key] for label, key in table_3.items()}, name="value").to_frame()

# %%
# The model it predicts with: five outputs, inputs ``speed`` and the disturbance ``temp_out``.

print(
    f"{model.A.shape[0]} states, sample time {model.sample_time:g} s; inputs "
    f"{model.input_names}, disturbances {model.disturbance_names}; outputs {model.output_names}"
)

# %%
# Fig. 15: the closed-loop run.

case.plot()

# %%
# Its KPIs over the 48 h (:class:`~hvaclab.bench.kpis.Kpis`) beside the study's Table 4 row
# (the study's power column looks mis-scaled against its cooling column: compare ratios).

k = case.kpis
power, temp_in, cooling = spec("mpc").study_table_4
print(
    f"energy {k.energy_elec:.2f} kWh, discomfort {k.discomfort:.2f} K h, "
    f"{k.compressor_starts} starts; median controller call {k.solve_time_us_p50:.0f} us"
)
print(
    f"mean power {k.power_elec_mean:.3f} kW (study {power}), mean indoor "
    f"{k.temp_in_mean:.2f} °C (study {temp_in}), mean cooling {k.power_cool_mean:.2f} kW "
    f"(study {cooling})"
)
