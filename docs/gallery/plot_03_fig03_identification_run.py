"""
Fig. 3: the identification run
==============================

The study identifies its control model on a 48 h open-loop simulation under a step of the
compressor command at full amplitude, sampled at 600 s.
:func:`hvaclab.design.experiments.run_excitation` runs that experiment on a plant and returns
the samples: the command and outdoor temperature (the inputs) and the five outputs.
"""

from hvaclab.design import run_excitation
from hvaclab.plant.plant import Plant
from hvaclab.report.figures import plot_identification_data

plant = Plant()  # the default house and unit under the bundled tirana-2023-07 weather
data = run_excitation(plant, "step", sample_time=600.0)
plot_identification_data(data, start=plant.weather.start)

# %%
# The first samples (index: time [s]; powers [W], temperatures [°C]):

data.head()
