"""
Fig. 3: the identification run
==============================

The study identifies its control model on a 48 h open-loop simulation under a step of the
compressor command at full amplitude, sampled at 600 s. hvaclab repeats that step every 6 h
(``"steps"``: minimum speed, full speed, minimum speed ...), so that the 30 % of the record kept
for testing holds steps too; the study's single step left it at one command
(docs/identification.md). :func:`hvaclab.design.experiments.run_excitation` runs the
experiment on a plant and returns the samples: the command and outdoor temperature (the
inputs) and the five outputs, the powers as their means over each sample.
"""

from hvaclab.design import run_excitation
from hvaclab.plant.plant import Plant
from hvaclab.report.figures import plot_identification_data

plant = Plant()  # the default house and unit under the bundled tirana-2023-07 weather
data = run_excitation(plant, "steps", sample_time=600.0, power_average=True)
plot_identification_data(data, start=plant.weather.start)

# %%
# The first samples (index: time [s]; powers [W], temperatures [°C]):

data.head()
