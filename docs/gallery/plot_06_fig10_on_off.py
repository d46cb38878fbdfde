"""
Fig. 10: On-Off control
=======================

The study's first controller is a thermostat: the compressor runs at full speed when the
indoor temperature rises above the set-point plus the hysteresis and stops below the set-point
minus it (26 ± 1 °C). :class:`~hvaclab.control.classical.OnOff`, registered as ``on-off``.

The run below uses the benchmark's conditions; :func:`hvaclab.bench.benchmark.run_benchmark`
runs all the controllers at once (Table 4).
"""

from hvaclab.bench.benchmark import WARMUP_HOURS
from hvaclab.bench.kpis import kpis
from hvaclab.comfort import default_band
from hvaclab.control import make, spec
from hvaclab.plant.plant import Plant
from hvaclab.report.figures import plot_plant_run
from hvaclab.sim import run_closed_loop
from hvaclab.units import SECONDS_PER_HOUR
from hvaclab.weather import tirana_2023_07
from hvaclab.weather.core import with_warmup

# The benchmark's conditions: the bundled 48 h after a 24 h warm-up with the same controller
# (the profile's first day repeated), perfect forecast, the study's comfort band (24-27 °C).
weather, _ = with_warmup(tirana_2023_07(), WARMUP_HOURS)
plant = Plant(weather=weather)
band = default_band()
controller = make("on-off", band=band)

run = run_closed_loop(controller, plant).since(WARMUP_HOURS * SECONDS_PER_HOUR)
plot_plant_run(run.plant, band=band, title="on-off")

# %%
# Its KPIs over the 48 h (:class:`~hvaclab.bench.kpis.Kpis`) beside the study's Table 4 row
# (the study's power column looks mis-scaled against its cooling column: compare ratios).

k = kpis(run.plant.timeseries, plant.dt, band, run.controller_log)
power, temp_in, cooling = spec("on-off").study_table_4
print(
    f"energy {k.energy_elec:.2f} kWh, discomfort {k.discomfort:.2f} K h, "
    f"{k.compressor_starts} starts"
)
print(
    f"mean power {k.power_elec_mean:.3f} kW (study {power}), mean indoor "
    f"{k.temp_in_mean:.2f} °C (study {temp_in}), mean cooling {k.power_cool_mean:.2f} kW "
    f"(study {cooling})"
)
