"""
Table 1: the plant beside ASHPC
===============================

The study checks its dynamic model against ASHPC, a steady-state balance of powers on the
manufacturer's compressor polynomials, at five operating points (cooling, input and thermal
power). :func:`hvaclab.sizing.validation.validation_table` does the same for hvaclab's plant at
the points of :data:`hvaclab.sizing.validation.DEFAULT_POINTS` (``hvaclab validate`` prints the
table and writes ``validation.csv``). :doc:`/validation` says what the two models share and
what an independent reference adds.
"""

import matplotlib.pyplot as plt
import pandas as pd

from hvaclab.sizing import validation_table

rows = validation_table()

# %%
# One row per operating point: ASHPC, the plant, and the plant's error against ASHPC (the
# study's "thermal power" is the condenser's rejection, its "input power" the compressor's).

quantities = {"power_cond": "thermal", "power_cool": "cooling", "power_comp": "input"}
records = []
for row in rows:
    record = {"T_out [°C]": row["temp_out"], "T_in [°C]": row["temp_in"], "u [-]": row["speed"]}
    for key, name in quantities.items():
        record[f"{name}, ASHPC [kW]"] = row["ashpc"][key] / 1e3
        record[f"{name}, plant [kW]"] = row["plant"][key] / 1e3
        record[f"{name}, error [%]"] = row["error_pct"][key]
    records.append(record)
table = pd.DataFrame(records)
table.round(2)

# %%
# The errors side by side. The study found its cooling and input power within about 20-23 % of
# ASHPC's, and its thermal power within 5 %.

errors = table[[f"{name}, error [%]" for name in quantities.values()]]
errors.columns = list(quantities.values())
ax = errors.plot.bar(figsize=(8, 3.5))
points = zip(table["T_out [°C]"], table["u [-]"], strict=True)
ax.set_xticklabels([f"{t:g} °C\nu = {u:g}" for t, u in points], rotation=0)
ax.axhline(0.0, color="k", lw=0.8)
ax.set_ylabel("plant minus ASHPC [%]")
ax.grid(alpha=0.3, axis="y")
plt.tight_layout()
