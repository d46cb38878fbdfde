"""
Table 4 and Fig. 17: the six controllers side by side
=====================================================

The study's summary runs its six controllers on the same 48 h and compares mean electrical
power, mean indoor temperature and mean cooling (Table 4), then the signed temperature error
and the energy (Fig. 17). :func:`hvaclab.bench.benchmark.run_benchmark` does that on one plant:
it identifies the study's models, designs each model-based controller on the plant, runs every
registered controller (the study's six and hvaclab's ``mpc-economic``) after a 24 h warm-up with
a perfect forecast, and computes their KPIs. It is ``hvaclab benchmark`` without the files;
:doc:`/study-comparison` discusses the result claim by claim.
"""

import pandas as pd

import hvaclab
from hvaclab.bench.benchmark import study_table_4
from hvaclab.bench.ranking import ACCEPTABLE_DISCOMFORT
from hvaclab.control import reference_id

result = hvaclab.run_benchmark(hvaclab.Scenario())  # the benchmark's default scenario
table = result.kpi_table()

# %%
# Table 4, hvaclab's columns: energy (corrected for the heat each controller leaves stored in
# the house, see :doc:`/user-guide`), discomfort, means, compressor starts.

columns = {
    "energy_elec": "energy [kWh]",
    "energy_elec_corrected": "corrected [kWh]",
    "discomfort": "discomfort [K h]",
    "power_elec_mean": "mean power [kW]",
    "temp_in_mean": "mean T_in [°C]",
    "power_cool_mean": "mean cooling [kW]",
    "compressor_starts": "starts",
}
ours = pd.DataFrame(table).T[list(columns)].rename(columns=columns)
ours.round(2)

# %%
# Beside the study's Table 4, as ratios to PI + hysteresis (the reference): the study's power
# column looks mis-scaled against its cooling column, so its ratios are what carry over.

reference = reference_id()
study = pd.DataFrame(study_table_4(), index=["power", "temp_in", "cooling"]).T
ratios = pd.DataFrame(
    {
        "study: energy ratio": study["power"] / study.loc[reference, "power"],
        "hvaclab: energy ratio (corrected)": ours["corrected [kWh]"]
        / ours.loc[reference, "corrected [kWh]"],
        "study: mean T_in [°C]": study["temp_in"],
        "hvaclab: mean T_in [°C]": ours["mean T_in [°C]"],
    }
)
ratios.round(2)

# %%
# The recommendation: the least corrected energy among the controllers within 0.5 K h of
# discomfort per 48 h.

limit = result.comfort_limit(ACCEPTABLE_DISCOMFORT)
print(f"recommended: {result.recommend()} (discomfort limit {limit:g} K h)")

# %%
# Fig. 17: the signed error of the indoor temperature against the 26 °C set-point over the
# 48 h, the energy and the discomfort of each controller.

result.plot()  # each controller over the period, the warm-up left out
