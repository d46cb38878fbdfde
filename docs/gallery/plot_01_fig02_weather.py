"""
Fig. 2: the outdoor temperature of 15-16 July 2023
==================================================

The study drives its house with 48 h of Tirana weather (15-16 July 2023). Its profile is not
published; hvaclab bundles a documented reconstruction, ``tirana-2023-07`` (ASHRAE design-day
shape, 38 °C on the 15th and 40 °C on the 16th, clear-sky irradiance): see
:func:`hvaclab.weather.profiles.tirana_2023_07`.
"""

from hvaclab.report.figures import plot_weather
from hvaclab.weather import load_weather

weather = load_weather("tirana-2023-07")
plot_weather(weather)

# %%
# The period and its extremes (a :class:`~hvaclab.weather.core.Weather` holds a DataFrame
# indexed by local time, one row a step):

data = weather.data
print(f"{weather.name}: {data.index[0]} to {data.index[-1]}, step {weather.spacing:g} s")
data[["temp_out", "ghi"]].describe().loc[["min", "mean", "max"]]
