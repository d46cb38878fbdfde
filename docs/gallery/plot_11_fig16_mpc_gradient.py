"""
Fig. 16: MPC with the gradient rule
===================================

The study's MPC (Fig. 15, Table 3) with the same gradient shutdown rule (delta = 1 K)
applied after its QP. Like the MPC it is built from a model identified on the plant it runs on
(:func:`hvaclab.design.models.mpc_model`).

The run below uses the benchmark's conditions; :func:`hvaclab.bench.benchmark.run_benchmark`
runs all the controllers at once (Table 4).
"""

from hvaclab import Scenario, run_case
from hvaclab.control import spec

# The benchmark's conditions (:class:`hvaclab.Scenario`'s defaults): the bundled 48 h after
# a 24 h warm-up with the same controller (the profile's first day repeated), perfect
# forecast, the study's comfort band (24-27 °C). :func:`hvaclab.run_case` builds the
# controller for the scenario's plant (its model identified on it), runs and scores it.
scenario = Scenario()
case = run_case(scenario, "mpc-gradient")
case.plot()

# %%
# Its KPIs over the 48 h (:class:`~hvaclab.bench.kpis.Kpis`) beside the study's Table 4 row
# (the study's power column looks mis-scaled against its cooling column: compare ratios).

k = case.kpis
power, temp_in, cooling = spec("mpc-gradient").study_table_4
print(
    f"energy {k.energy_elec:.2f} kWh, discomfort {k.discomfort:.2f} K h, "
    f"{k.compressor_starts} starts"
)
print(
    f"mean power {k.power_elec_mean:.3f} kW (study {power}), mean indoor "
    f"{k.temp_in_mean:.2f} °C (study {temp_in}), mean cooling {k.power_cool_mean:.2f} kW "
    f"(study {cooling})"
)
