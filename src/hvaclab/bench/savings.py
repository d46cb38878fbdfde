r"""
Where a controller's saving comes from: less delivered cooling (or heating), or a better COP.

A controller's electricity is what it delivers over the COP it delivers it at,
:math:`E = Q / COP`. Against a reference controller the saving splits exactly into

.. math::

    E_r - E_c = \underbrace{\frac{Q_r - Q_c}{COP_r}}_{\text{delivered less}}
    + \underbrace{Q_c \left(\frac{1}{COP_r} - \frac{1}{COP_c}\right)}_{\text{at a better COP}}

the first part the electricity the reference would have spent on the thermal energy the
candidate did not deliver, the second what the candidate saved on what it did deliver by running
at another part load (on a variable-speed unit: slower, where its COP is higher). Delivering less
is not free: it is paid in comfort (a warmer house in summer) or in heat taken from the
building's mass, which the benchmark's end-state rule prices. The split is of the electricity
the KPIs count (``energy_elec`` and ``energy_cool``; the COP is their ratio, ``cop_mean``).
"""

from __future__ import annotations


def saving_split(reference, candidate) -> dict[str, float]:
    """
    Split a candidate's saving against a reference into delivered-less and better-COP parts.

    Parameters
    ----------
    reference, candidate : Kpis or mapping
        The two runs' KPIs: ``energy_elec`` and ``energy_cool`` [kWh] (attributes or keys).

    Returns
    -------
    dict
        ``saving`` (:math:`E_r - E_c`), ``delivered_less`` and ``better_cop`` [kWh], which add up
        to it exactly, and the three as percentages of :math:`E_r` (``*_pct``); NaN when the
        reference used no energy.
    """

    def get(kpis, name: str) -> float:
        return float(kpis[name] if isinstance(kpis, dict) else getattr(kpis, name))

    e_r, q_r = get(reference, "energy_elec"), get(reference, "energy_cool")
    e_c, q_c = get(candidate, "energy_elec"), get(candidate, "energy_cool")
    if not (e_r > 0.0 and e_c > 0.0 and q_r > 0.0 and q_c > 0.0):
        nan = float("nan")
        return {k: nan for k in ("saving", "delivered_less", "better_cop")} | {
            f"{k}_pct": nan for k in ("saving", "delivered_less", "better_cop")
        }
    cop_r, cop_c = q_r / e_r, q_c / e_c
    delivered = (q_r - q_c) / cop_r
    better = q_c * (1.0 / cop_r - 1.0 / cop_c)
    out = {"saving": e_r - e_c, "delivered_less": delivered, "better_cop": better}
    out |= {f"{k}_pct": 100.0 * v / e_r for k, v in list(out.items())}
    return out
