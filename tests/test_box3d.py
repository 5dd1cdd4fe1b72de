"""The 3-D box as a first-class case (issue 16, item 5): a small slab runs through a whole beat
from the command line with the default 3-D set-up (completed orthotropic law, rollers on the
three faces through the origin), on 1 and 2 ranks alike, and contracts along its fibres.

Before, the same command stopped with a NaN in Newton at t = 4.95 ms (the 2-D rollers left the
z translation free) or, with a clamped face, at t ~ 10 ms as T_A rose (the paper's three
invariants leave the sheet-normal modes without stiffness in 3-D)."""
import numpy as np
from mpi4py import MPI

from emsolver.app import cli
from emsolver.app.loading import load_config
from emsolver.config import default_bcs
from emsolver.outputs.iohelpers import read_csv

SLAB = ["tissue.size=[0.4, 0.2, 0.1]", "tissue.mech_cells=[4, 2, 1]", "tissue.refinement=2",
        "case.dt=0.1", "case.t_end=100", "cell.prepace_beats=0", "output.interval=2",
        "output.vtx_interval=0", "output.snapshots=[]", "output.plots=false",
        "output.checkpoint_interval=0",
        'probes=[{name="P", x=[0.3, 0.1, 0.05]}]', "output.electrodes=[[0.8, 0.1, 0.05]]"]


def test_3d_defaults_follow_the_dimension():
    cfg = load_config(None, ["tissue.size=[1.0, 0.5, 0.2]", "tissue.mech_cells=[10, 5, 2]"])
    assert cfg.tissue.fibre == (1.0, 0.0, 0.0)
    assert cfg.mechanics.bcs == default_bcs(3)
    assert [(s.lower, s.upper) for s in cfg.stimuli] == [((0.0, 0.0, 0.0), (0.05, 0.05, 0.2))]
    assert [p.x for p in cfg.probes] == [(0.1875, 0.1875, 0.1), (0.5, 0.5, 0.1)]
    assert load_config(None).mechanics.bcs == default_bcs(2)   # 2-D unchanged


def test_slab_activates_and_contracts_from_the_command_line(tmp_shared):
    """100 ms of a beat (the activation, done by 8 ms, and Land's tension at its peak, 7.2 kPa
    with the fibres 24 % short): the 3-D tissue path from the CLI. The repolarisation maps are
    checked on the 2-D tissue (test_maps_rest)."""
    out = tmp_shared / "slab"
    rc = cli.main(["run", "--quiet", "--output", str(out)] + [a for s in SLAB for a in ("--set", s)])
    assert rc == 0
    MPI.COMM_WORLD.barrier()
    if MPI.COMM_WORLD.rank != 0:
        return
    at = np.load(out / "maps.npz")["at"]
    assert np.all(np.isfinite(at)), "every electrical DOF activates"
    p = read_csv(out / "probes.csv")
    assert p["t"][-1] == 100.0
    peak = int(np.argmax(p["P.T_A"]))
    assert p["P.T_A"][peak] > 1.0                      # kPa: the tissue contracts ...
    assert p["P.lambda"][peak] < 0.99                  # ... and shortens along its fibres
    assert np.all(np.isfinite(p["P.lambda"]))
