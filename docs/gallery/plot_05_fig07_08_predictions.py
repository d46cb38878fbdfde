"""
Figs. 7 and 8: two models against the test data
===============================================

The study shows two structures simulated over the 30 % of the data kept for testing: ARX(3,3,0),
which the information criteria favour (Fig. 7), and ARX(2,2,0), the one it chose by FIT
(Fig. 8). Here the same pair on hvaclab's plant: the structure with the least FPE, and the one
:func:`~hvaclab.design.experiments.identification` chose. Each output's model is simulated
from the test part's first sample on (MATLAB's ``compare``, prediction horizon infinite).
"""

import dataclasses

from hvaclab.design import identification
from hvaclab.ident.excitation import INPUTS
from hvaclab.ident.search import structure_rows
from hvaclab.plant.plant import Plant
from hvaclab.report.figures import plot_predictions

plant = Plant()
result = identification(plant)
inputs = result.data[list(INPUTS)].to_numpy()


def as_if_chosen(structure):
    """The identification result with ``structure``'s models, fitted on the estimation part."""
    models = {
        name: structure.model().fit(result.data[name].to_numpy()[: result.n_train],
                                    inputs[: result.n_train])
        for name in result.models
    }  # fmt: skip
    rows = structure_rows(result.table, structure).set_index("output")
    fit = {name: float(rows.loc[name, "fit_sim_test"]) for name in result.models}
    return dataclasses.replace(result, selected=structure, models=models, fit_test_pct=fit)


# %%
# Fig. 7: the FPE minimum. The choice never takes a structure whose model of some output is
# unstable (every output is a stable physical quantity), whatever its FIT on this test part.

fpe_best = as_if_chosen(result.fpe_min)
stable = bool(structure_rows(result.table, result.fpe_min)["stable"].all())
axes = plot_predictions(
    result.data, fpe_best.predictions(), fpe_best.fit_test_pct, start=plant.weather.start
)
axes[0].set_title(
    f"ARX{result.fpe_min.label}: least FPE ({'stable' if stable else 'an output unstable'})",
    fontsize="medium",
)

# %%
# Fig. 8: the chosen structure (the fewest parameters within 1 point of the best
# cross-validated FIT of the indoor temperature and the electrical power).

axes = plot_predictions(
    result.data, result.predictions(), result.fit_test_pct, start=plant.weather.start
)
axes[0].set_title(f"ARX{result.selected.label}: chosen", fontsize="medium")
for name, fit in result.fit_test_pct.items():
    print(f"{name}: FIT {fit:.1f} %")
