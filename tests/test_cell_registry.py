"""Cell models as parts (issue 28, item 1): the registry (emsolver/ionic/registry.py, read by
emsolver/app/build.py and the single-cell driver), the cell protocol
(emsolver/ionic/base.py) that the loop, pre-pacing, outputs and regions read, and the config
errors for a model or layer the registry does not know."""
import dataclasses
import subprocess
import sys

import numpy as np
import pytest
from conftest import REPO
from dolfinx import fem
from mpi4py import MPI

import emsolver.app.build as build
from emsolver.app.build import CELL_MODELS, CellModelEntry, build_solver, check_cell
from emsolver.app.loading import load_config
from emsolver.coupling.prepace import prepace_cells
from emsolver.errors import ConfigError
from emsolver.ionic import cell as cell_driver
from emsolver.ionic.tt06 import TT06

# a tiny box with a region that sets Ko, f_ATP and the cell type (S3: I_sac on)
TINY = ["tissue.size=[0.2, 0.1]", "tissue.mech_cells=[4, 2]", "tissue.refinement=2",
        "case.dt=0.1", "case.t_end=5", "case.scenario=S3", "cell.prepace_beats=0",
        'stimuli=[{lower=[0.0, 0.0], upper=[0.025, 0.1], duration=1.0, amplitude=200000.0}]',
        'probes=[{name="A", x=[0.1, 0.05]}]', "electrics.ksp_rtol=1e-12",
        "mechanics.snes_rtol=1e-11"]
ISCHEMIC = 'shape="box", lower=[0.1, 0.0], upper=[0.2, 0.1], width=0.02, Ko=9.0, f_atp=0.004'
REGION = f"regions=[{{{ISCHEMIC}}}]"
REGION_M = f'regions=[{{{ISCHEMIC}, cell_type="M"}}]'


class Relabelled(TT06):
    """TT06 registered under another name with other layer names: a model the loop has never
    heard of, whose numerics are TT06's (code k is still TT06's layer k)."""
    name = "relabelled"
    cell_type_names = ("outer", "inner", "middle")


class KoOnly(TT06):
    """A model whose only region field is Ko."""
    name = "ko_only"
    region_fields = ("Ko",)


@pytest.fixture
def registered(monkeypatch):
    """Relabelled and KoOnly in the registry for one test."""
    params = CELL_MODELS["tt06"].parameters
    monkeypatch.setitem(CELL_MODELS, "relabelled", CellModelEntry(Relabelled, params))
    monkeypatch.setitem(CELL_MODELS, "ko_only", CellModelEntry(KoOnly, params))


@pytest.mark.serial
def test_the_cell_driver_builds_a_registered_model(registered):
    """The single-cell driver (`emsolver cell`, ionic/cell.py) reads the same registry
    (ionic/registry.py): a model registered there is a model of make_cell at once, built with
    its own layers, defaults and region fields."""
    cell = cell_driver.make_cell("relabelled", Ko=7.0)
    assert type(cell) is Relabelled and cell.cell_type_names[cell.cell_type[0]] == "outer"
    assert cell.Ko[0] == 7.0 and cell.f_atp[0] == 0.0
    np.testing.assert_array_equal(cell.states, TT06(1).states)    # its first layer's state
    cell = cell_driver.make_cell("ko_only", cell_type="endo")
    assert type(cell) is KoOnly and cell.cell_type[0] == 1
    np.testing.assert_array_equal(cell.states, TT06(1, cell_type="endo").states)
    with pytest.raises(ValueError, match="the ko_only cell model has no f_atp"):
        cell_driver.make_cell("ko_only", f_atp=0.01)
    with pytest.raises(ValueError, match="unknown cell model 'torus'"):
        cell_driver.make_cell("torus")


@pytest.mark.serial
def test_every_entry_carries_the_cell_protocol():
    """Name = registry key; Ca_i's row; layer codes; region fields as writable per-point
    arrays; the constructor keywords pre-pacing and the builder use."""
    assert "tt06" in CELL_MODELS and TT06.name == "tt06"
    for key, entry in CELL_MODELS.items():
        cls = entry.model
        assert cls.name == key
        assert all(isinstance(n, str) for n in cls.cell_type_names) and cls.cell_type_names
        n = 3
        sac = getattr(cls, "has_sac", True)
        model = cls(n, params=entry.parameters(load_config(None).cell),
                    cell_type=np.arange(n, dtype=np.int8) % len(cls.cell_type_names),
                    **{f: np.full(n, 0.5) for f in cls.region_fields}, sac=sac,
                    stim_in_Ki=False)
        # Ca_i in mM, the active model's input (TT06 "Ca_i"; ToR-ORd's CellML "cai")
        assert model.state_names[model.calcium_index].lower().split(".")[-1] in ("ca_i", "cai")
        assert model.cell_type.dtype == np.int8 and model.stretch.shape == (n,)
        for f in cls.region_fields:
            arr = getattr(model, f)
            assert arr.dtype == np.float64 and arr.shape == (n,) and arr.flags.writeable
        # pre-pacing paces a cell whose stimulus is carried by K+ (the constructor's default)
        paced = cls(n, cell_type=model.cell_type)
        assert paced.pace(0.02, 10) is None and np.isfinite(paced.states).all()
    assert TT06.cell_type_names == ("epi", "endo", "M") and TT06.region_fields == ("Ko", "f_atp")
    # code k means cell_type_names[k]: the string and the code build the same cell
    for k, layer in enumerate(TT06.cell_type_names):
        assert np.array_equal(TT06(1, cell_type=layer).states,
                              TT06(1, cell_type=np.array([k], np.int8)).states)


@pytest.mark.serial
@pytest.mark.parametrize("overrides, message", [
    (["cell.model=torord2"], "cell.model = 'torord2': unknown cell model; choices: tt06"),
    (["cell.model=file", "cell.file=my.cellml"], "cell.file = 'my.cellml': cell model file"),
    (["cell.file=my.cellml"], "cell.file = 'my.cellml': only read with cell.model = 'file'"),
    (["cell.cell_type=purkinje"], "cell.cell_type = 'purkinje': not a cell type of the tt06"),
])
def test_a_model_or_layer_the_registry_lacks_is_one_config_error(overrides, message):
    cfg = load_config(None, overrides)     # the schema takes any name: the registry decides
    with pytest.raises(ConfigError) as e:
        check_cell(cfg)
    assert message in str(e.value)
    with pytest.raises(ConfigError):       # and the builder checks first, before the meshes
        build.build_parts(cfg)


@pytest.mark.serial
def test_layers_and_region_fields_are_the_models_own(registered):
    """A region's cell type must be one of the model's layers; a region may set only the
    fields the model has."""
    ok = load_config(None, TINY + ["cell.model=relabelled", "cell.cell_type=inner", REGION])
    assert check_cell(ok) is Relabelled
    with pytest.raises(ConfigError, match=r"regions\[0\].cell_type = 'M': not a cell type of "
                                          r"the relabelled cell model \(its cell types: outer, "
                                          r"inner, middle\)"):
        check_cell(load_config(None, TINY + ["cell.model=relabelled", "cell.cell_type=outer",
                                             REGION_M]))
    # cell.cell_type = "" (the default): the model's own default layer, here its first
    assert check_cell(load_config(None, TINY + ["cell.model=relabelled"])) is Relabelled
    with pytest.raises(ConfigError, match=r"cell.cell_type = 'epi'"):   # TT06's layer name
        check_cell(load_config(None, TINY + ["cell.model=relabelled", "cell.cell_type=epi"]))
    with pytest.raises(ConfigError, match=r"regions\[0\].f_atp: the ko_only cell model has no "
                                          r"per-point f_atp \(its region fields: Ko\)"):
        check_cell(load_config(None, TINY + ["cell.model=ko_only", REGION]))


@pytest.mark.serial
def test_an_unknown_model_exits_2_from_the_command_line(tmp_path):
    out = tmp_path / "run"
    r = subprocess.run([sys.executable, "-m", "emsolver", "run", "--set", "cell.model=nosuch",
                        "--output", str(out)], cwd=REPO, capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 2
    assert "cell.model = 'nosuch': unknown cell model; choices: tt06" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr
    assert not out.exists()                # refused before anything is written


@pytest.mark.serial   # the registry is rank-free; TT06 runs on 2 ranks elsewhere
def test_a_model_the_loop_never_named_runs_as_its_numerics(registered):
    """Relabelled (TT06's kernels, other names) through the registry: the builder's regions,
    pre-pacing and the coupled loop give TT06's states bit for bit, the layers mapped by name
    (inner = endo, middle = M)."""
    def run(model, inner, middle):
        cfg = load_config(None, TINY + [f"cell.model={model}", f"cell.cell_type={inner}",
                                        REGION_M])
        # the region's layer by the model's name (RegionConfig's schema lists TT06's layers:
        # set on the loaded config)
        region = dataclasses.replace(cfg.regions[0], cell_type=middle)
        s = build_solver(dataclasses.replace(cfg, regions=(region,)))
        prepace_cells(s, 1, dt=0.05)
        for _ in range(30):
            s.step()
        return s
    ref, got = run("tt06", "endo", "M"), run("relabelled", "inner", "middle")
    assert type(got.cell) is Relabelled and type(ref.cell) is TT06
    assert set(np.unique(got.cell.cell_type)) == {1, 2}     # both layers are present
    for f in ("Ko", "f_atp", "cell_type"):
        assert np.array_equal(getattr(got.cell, f), getattr(ref.cell, f)), f
    for name, want in ref.state().items():
        have = got.state()[name]
        have, want = (a.x.array if isinstance(a, fem.Function) else a for a in (have, want))
        assert np.array_equal(have, want), name
    assert MPI.COMM_WORLD.allreduce(float(ref.electrics.v.x.array.max()), MPI.MAX) > 0.0


@pytest.mark.serial
@pytest.mark.parametrize("scenario", ["S2", "S4"])
def test_torord_runs_in_tissue(scenario):
    """cell.model = "torord" (the generated ToR-ORd fkatp): a tiny box steps with finite
    states and resting near its CellML resting potential, in S4 with the seed paper's I_sac as
    a split step (tests/test_stretch_activated.py checks the current), its [cell] constants
    reaching the model."""
    cfg = load_config(None, [o for o in TINY if not o.startswith("case.scenario")] +
                      ["cell.model=torord", f"case.scenario={scenario}", "cell.Ko=5.0",
                       "regions=[]", "cell.G_Ko=0.02"])
    solver = build_solver(cfg)
    assert solver.cell.name == "ToR-ORd" and type(solver.cell).name == "torord"
    assert solver.cell.sac == (scenario == "S4") and solver.cell.sac_parameters.G_Ko == 0.02
    v0 = solver.cell.states[0].copy()
    assert np.all((-95.0 < v0) & (v0 < -85.0))
    for _ in range(20):
        solver.step()
    assert np.isfinite(solver.cell.states).all()


MS = REPO / "tests" / "data" / "mitchell_schaeffer_mV.cellml"


@pytest.mark.serial
def test_a_users_cellml_file_runs_in_tissue(tmp_path):
    """cell.model = "file": the user's model (Mitchell-Schaeffer, one layer, no ions) is a
    class of the registry's kind built from cell.file; it runs in S2 and excites; S3 (I_sac
    needs Na_i, K_i, Na_o, Ko) and a file that does not parse are one ConfigError each."""
    base = [o for o in TINY if not o.startswith("case.scenario")] + [
        "cell.model=file", f'cell.file="{MS}"', "regions=[]"]
    cfg = load_config(None, base + ["case.scenario=S2"])
    model = check_cell(cfg)
    assert model.name == "file" and model.cell_type_names == ("default",)
    assert model.region_fields == () and not model.has_sac
    solver = build_solver(cfg)
    for _ in range(30):
        solver.step()
    v = solver.cell.states[0]
    assert np.isfinite(solver.cell.states).all()
    assert MPI.COMM_WORLD.allreduce(float(v.max()), MPI.MAX) > 0.5 * 100.0 - 80.0
    with pytest.raises(ConfigError, match="I_sac, which the"):
        check_cell(load_config(None, base + ["case.scenario=S3"]))
    bad = tmp_path / "broken.cellml"
    bad.write_text("<model>not CellML")
    with pytest.raises(ConfigError, match="cell.file"):
        check_cell(load_config(None, [o for o in base if not o.startswith("cell.file")] +
                               [f'cell.file="{bad}"', "case.scenario=S2"]))
