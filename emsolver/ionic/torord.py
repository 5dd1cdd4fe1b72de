"""ToR-ORd with the ATP-sensitive K+ current (Tomek et al. 2019, eLife 8:e48890), through the
generated path (emsolver/ionic/generated.py).

Equations: the published fkatp CellML of jtmff/torord, shipped in emsolver/ionic/data/torord/
(README.md there: origin, commit, licence). The three files (endo, epi, mid) differ only in the
constant `celltype` (0 endo, 1 epi, 2 mid: the model's own switch of the cell-type scalings) and
in their initial states, so one kernel serves all three: `cell_type` codes k = celltype k =
CELL_TYPES[k], and the initial states of each type come from its own file. Per-point fields an
ischemic region sets: `Ko` [mM] (the CellML's ko, 5 mM by default) and `f_atp` (its fkatp, the
open fraction of K_ATP channels; I_KATP = fkatp gkatp (ko/5)^0.24 / (1 + (ATP/K_ATP)^2) (V-E_K)
with gkatp 4.3195 mS/uF, ATP 2 mM, K_ATP 0.25 mM: at f_atp = 1, 0.066 mS/uF).
Ca_i (`cai`, row `calcium_index`) is in mM, the unit emsolver's active models (Land 2012, Land
2017) take. ToR-ORd has no stretch-activated current of its own: with sac=True (S3, S4) the
seed paper's I_sac (stretch_activated.py) joins it as a split step, its Na+ and K+ carried into
nai and ki with the CellML's own factor Acap/(F vmyo).
"""
from __future__ import annotations

import pathlib

from .generated import GeneratedCell, ModelSpec

_DATA = pathlib.Path(__file__).resolve().parent / "data" / "torord"
CELL_TYPES: tuple[str, ...] = ("endo", "epi", "mid")   # index = CellML celltype = int8 code

SPEC = ModelSpec(
    name="ToR-ORd",
    sources=tuple(str(_DATA / f"ToRORd_fkatp_{f}.cellml") for f in ("endo", "epi", "endo_mid")),
    cell_type_names=CELL_TYPES,
    cell_type_parameter="celltype",
    shipped=str(_DATA / "generated"),
)


class ToRORd(GeneratedCell):
    """ToR-ORd fkatp at `num_points` points; TT06's constructor keywords (base.CellModel)."""

    # what the registry reads before anything is built (build.check_cell)
    name = "torord"
    cell_type_names = CELL_TYPES
    region_fields = ("Ko", "f_atp")
    has_sac = True           # the seed paper's I_sac as a split step (S3, S4)
    default_cell_type = "epi"   # the seed paper's tissue (cell.cell_type = "")

    def __init__(self, num_points: int, params=None, cell_type="endo", Ko=5.0, f_atp=0.0,
                 stretch=1.0, sac: bool = False, stim_in_Ki: bool = True, sac_parameters=None):
        super().__init__(SPEC, num_points, params=params, cell_type=cell_type, stretch=stretch,
                         sac=sac, stim_in_Ki=stim_in_Ki, sac_parameters=sac_parameters, Ko=Ko,
                         f_atp=f_atp)


if __name__ == "__main__":     # python -m emsolver.ionic.torord: refresh the shipped code
    from .generated import ship
    print(f"wrote {ship(SPEC)}")
