"""
The validation table: ASHPC's balance of powers beside the dynamic plant's steady state.

Like the study's Table 1 (seed section 3), each operating point gives condenser, evaporator
(cooling) and compressor power from both models and their relative difference. The plant side
is the physical cycle solution (:func:`hvaclab.plant.steady.steady_state`), which the dynamic
plant reaches under constant conditions (tested), to within its performance map's
interpolation error (below 0.5 % at these points).
"""

from __future__ import annotations

import numpy as np

from hvaclab.plant.heat_pump import HeatPumpParams
from hvaclab.plant.steady import steady_state
from hvaclab.psychro import P_STANDARD, hum_ratio_from_rel_hum
from hvaclab.sizing.ashpc import ashpc_point
from hvaclab.sizing.compressor_map import CompressorMap

#: Operating points (outdoor [°C], indoor [°C], command [-]): full speed across outdoor
#: temperatures, then part speeds at 35 °C.
DEFAULT_POINTS = (
    (25.0, 27.0, 1.0),
    (30.0, 27.0, 1.0),
    (35.0, 27.0, 1.0),
    (40.0, 27.0, 1.0),
    (45.0, 27.0, 1.0),
    (35.0, 27.0, 0.6),
    (35.0, 27.0, 0.23),
)
#: Indoor relative humidity of the table (the AHRI rating's 19.4 °C wet bulb at 26.7 °C). [-]
DEFAULT_REL_HUM = 0.5
#: Outdoor temperatures of the validation figure. [°C]
SWEEP_TEMPS_OUT = tuple(float(t) for t in np.arange(20.0, 46.1, 2.0))
#: Quantities compared.
COMPARED = ("power_cond", "power_cool", "power_comp")


def validation_table(
    points=DEFAULT_POINTS,
    *,
    rel_hum: float = DEFAULT_REL_HUM,
    heat_pump: HeatPumpParams | None = None,
    compressor_map: CompressorMap | None = None,
    pressure: float = P_STANDARD,
) -> list[dict]:
    """
    ASHPC and the plant at each operating point.

    Parameters
    ----------
    points : sequence of (temp_out [°C], temp_in [°C], speed [-])
        Operating points.
    rel_hum : float
        Indoor relative humidity, as a fraction. [-]
    heat_pump : HeatPumpParams, optional
        The unit (default: the default unit).
    compressor_map : CompressorMap, optional
        ASHPC's compressor (default: the scaled ACHP 3-ton map).
    pressure : float
        Barometric pressure. [Pa]

    Returns
    -------
    list of dict
        One per point: ``temp_out``, ``temp_in``, ``speed``, ``rel_hum``; ``ashpc`` and
        ``plant`` each with ``power_cond``, ``power_cool``, ``power_comp`` [W] plus
        ``temp_evap``, ``temp_cond`` [°C]; ``error_pct`` (plant minus ASHPC over ASHPC) [%];
        ``balance_pct`` for both models (condenser minus cooling minus compressor, over the
        condenser) [%]; ``warning`` (None, or why the ASHPC point is extrapolated).
    """
    hp = heat_pump or HeatPumpParams()
    rows = []
    for temp_out, temp_in, speed in points:
        hum = float(hum_ratio_from_rel_hum(temp_in, rel_hum, pressure))
        ashpc = ashpc_point(
            speed,
            temp_in,
            temp_out,
            hum,
            heat_pump=hp,
            compressor_map=compressor_map,
            pressure=pressure,
        )
        plant = steady_state(speed, temp_in, temp_out, hum, hp, pressure)
        keep = (*COMPARED, "temp_evap", "temp_cond")
        row = {
            "temp_out": float(temp_out),
            "temp_in": float(temp_in),
            "speed": float(speed),
            "rel_hum": float(rel_hum),
            "ashpc": {k: ashpc[k] for k in keep},
            "plant": {k: plant[k] for k in keep},
            "error_pct": {k: 100.0 * (plant[k] - ashpc[k]) / ashpc[k] for k in COMPARED},
            "balance_pct": {
                name: 100.0
                * (m["power_cond"] - m["power_cool"] - m["power_comp"])
                / m["power_cond"]
                for name, m in (("ashpc", ashpc), ("plant", plant))
            },
            "warning": None
            if ashpc["in_envelope"]
            else (
                f"ASHPC point at evaporating {ashpc['temp_evap']:.1f} °C / condensing "
                f"{ashpc['temp_cond']:.1f} °C lies outside the compressor map's validated "
                f"envelope: extrapolated"
            ),
        }
        rows.append(row)
    return rows


def sweep_outdoor(
    speeds=(0.23, 1.0),
    temps_out=SWEEP_TEMPS_OUT,
    *,
    temp_in: float = 27.0,
    rel_hum: float = DEFAULT_REL_HUM,
    heat_pump: HeatPumpParams | None = None,
    compressor_map: CompressorMap | None = None,
) -> dict:
    """
    Both models across outdoor temperature at fixed speeds (the validation figure's data).

    Returns
    -------
    dict
        ``temps_out`` [°C] and, per speed, ``ashpc`` and ``plant`` arrays of
        :data:`COMPARED` [W].
    """
    points = [(t, temp_in, s) for s in speeds for t in temps_out]
    rows = validation_table(
        points, rel_hum=rel_hum, heat_pump=heat_pump, compressor_map=compressor_map
    )
    speeds_out: dict = {}
    out = {"temps_out": np.asarray(temps_out, dtype=float), "speeds": speeds_out}
    n = len(temps_out)
    for i, speed in enumerate(speeds):
        chunk = rows[i * n : (i + 1) * n]
        speeds_out[speed] = {
            model: {k: np.array([r[model][k] for r in chunk]) for k in COMPARED}
            for model in ("ashpc", "plant")
        }
    return out


def flat_rows(rows, keys, models, compared) -> list[dict]:
    """
    Comparison rows as flat records for a CSV.

    The condition ``keys``, each model's values as ``<model>_<quantity>``, the errors as
    ``error_pct_<quantity>``, and ``warning`` where a row has one.

    Parameters
    ----------
    rows : list of dict
        :func:`validation_table`'s or :func:`hvaclab.sizing.seer.reference_comparison`'s rows.
    keys, models, compared : sequence of str
        The condition columns, the models' names and the compared quantities.
    """
    out = []
    for row in rows:
        record = {k: row[k] for k in keys}
        for model in models:
            for key, value in row[model].items():
                record[f"{model}_{key}"] = value
        for key in compared:
            record[f"error_pct_{key}"] = row["error_pct"][key]
        if "warning" in row:
            record["warning"] = row["warning"] or ""
        out.append(record)
    return out
