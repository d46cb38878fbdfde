"""
Table 2, Figs. 5 and 6: the ARX order search
============================================

On the identification run (Fig. 3), the study fits one MISO ARX model per output for every
structure (na, nb, nk) of a grid, on the first 70 % of the samples, and compares the structures
by FPE and nAIC (on the estimation part) and by FIT (on the remaining 30 %). It chose
ARX(2,2,0): FPE 2.1, nAIC -75.33, mean FIT 87.22 %.

:func:`hvaclab.design.experiments.identification` runs the same study on a plant: the
excitation (the study's step repeated every 6 h), :func:`hvaclab.ident.search.order_search`
over the grid, the choice (the fewest parameters within 1 point of the best cross-validated
FIT of the indoor temperature and the electrical power, never an unstable structure) and the
state-space model for control.
"""

from hvaclab.design import identification
from hvaclab.ident import summary_table
from hvaclab.plant.plant import Plant
from hvaclab.report.figures import plot_order_criteria

result = identification(Plant())
print(
    f"chosen {result.selected.label}; FPE minimum {result.fpe_min.label}, "
    f"nAIC minimum {result.naic_min.label}"
)

# %%
# Table 2: the best structures by mean simulation FIT on the test part, with MATLAB's
# multi-output FPE and nAIC (outputs in °C and kW together).

best = summary_table(result.table).head(6)
best[["structure", "fpe_multi", "naic_multi", "fit_sim_test", "stable"]].round(2)

# %%
# Figs. 5 and 6: FPE (over its minimum) and nAIC of every structure, one line per output.

plot_order_criteria(result.table)
