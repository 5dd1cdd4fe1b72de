"""Run one case to disk: outputs written as the run goes, progress on rank 0.

    results/<name>/config.toml   the resolved configuration (loadable by `emsolver run`)
    results/<name>/run.json      versions, status, per-phase timings (rewritten atomically)
    results/<name>/probes.csv    v, Ca_i, T_A, lambda, dlambda/dt at the probes (appended)
    results/<name>/ecg.csv       unipolar pseudo-ECG at the electrodes (appended)
    results/<name>/maps.npz      AT, RT, APD at every electrical DOF
    results/<name>/v.bp, u.bp    VTX for ParaView; snapshots/*.npz for the deformed-AP figures
"""
from __future__ import annotations

import math
import platform
import sys
import time
from pathlib import Path

import numpy as np
import ufl
from dolfinx import fem
from mpi4py import MPI

from .config import RunConfig, to_dict, to_toml
from .coupled import CAI, CoupledSolver, SimulationDiverged
from .iohelpers import (CsvAppender, VTXOutput, atomic_write_json, atomic_write_text,
                        write_dof_npz)
from .maps import ActivationMaps
from .probes import PointProbes


def versions() -> dict:
    import basix
    import dolfinx
    import numba
    import petsc4py
    import ufl as _ufl

    from . import __version__
    return {"emsolver": __version__, "dolfinx": dolfinx.__version__, "basix": basix.__version__,
            "ufl": _ufl.__version__, "petsc4py": petsc4py.__version__, "numba": numba.__version__,
            "numpy": np.__version__, "python": sys.version.split()[0],
            "platform": platform.platform(), "mpi_size": MPI.COMM_WORLD.size}


def prepace_cells(solver: CoupledSolver) -> None:
    """Pace every cell alone at 1 Hz at its own [K+]o / f_ATP (CellML stimulus -52 uA/uF, 1 ms)
    and start the tissue from the end of the last diastole. The paper starts from "resting
    values"; a quiescent TT06 drifts to a depleted SR (peak Ca_i ~0.14 uM, no contraction), so
    paced diastole is the meaningful resting state. An inexcitable Ko 20 mM cell just rests at
    about -51 mV. Points with the same parameters share one integration."""
    cfg, cell = solver.cfg, solver.cell
    c = cfg.cell
    if c.prepace_beats <= 0 or cell.num_points == 0:
        return
    from .ionic.tt06 import TT06
    key = np.column_stack([np.round(cell.Ko, 10), np.round(cell.f_atp, 12), cell.cell_type])
    uniq, inverse = np.unique(key, axis=0, return_inverse=True)
    single = TT06(len(uniq), params=cell.params, cell_type=uniq[:, 2].astype(np.int8),
                  Ko=uniq[:, 0], f_atp=uniq[:, 1], sac=False)
    nsteps = int(round(c.prepace_beats * c.prepace_bcl / c.prepace_dt))
    single.pace(c.prepace_dt, nsteps, bcl=c.prepace_bcl)
    cell.states[:] = single.states[:, inverse.ravel()]
    solver.electrics.v.x.array[: solver.n_owned] = cell.states[0]
    solver.electrics.v.x.scatter_forward()
    # Diastolic troponin/cross-bridge state for the resting Ca_i (isometric, lambda = 1).
    ones, zeros = np.ones(cell.num_points), np.zeros(cell.num_points)
    for _ in range(200):
        solver.active.step(10.0, cell.states[CAI], ones, zeros)


class _Progress:
    """One line every ~5 % of the run (rank 0), with the ETA."""

    def __init__(self, comm, t_end, enabled=True):
        self.on = enabled and comm.rank == 0
        self.t_end, self.t0, self.next = t_end, time.perf_counter(), 0.0

    def __call__(self, t, extra=""):
        if not self.on or t < self.next:
            return
        self.next = t + 0.05 * self.t_end
        el = time.perf_counter() - self.t0
        eta = el * (self.t_end - t) / t if t > 0 else float("nan")
        print(f"  t = {t:8.2f} / {self.t_end:.0f} ms  {100 * t / self.t_end:5.1f} %  "
              f"elapsed {el:7.1f} s  ETA {eta:7.1f} s {extra}", flush=True)


def run_case(cfg: RunConfig, outdir: str | Path, comm: MPI.Comm = MPI.COMM_WORLD,
             progress: bool = True, restart: bool = False) -> dict:
    """Run `cfg` writing into outdir; returns the run summary (also in run.json).

    restart=True continues from outdir/checkpoint (written by an earlier run of the same
    tissue, on any number of ranks) up to cfg.case.t_end, appending to the traces."""
    from .checkpoint import load_checkpoint, save_checkpoint

    outdir = Path(outdir)
    ckpt = outdir / "checkpoint"
    if restart and not comm.bcast((ckpt / "checkpoint.json").is_file() if comm.rank == 0
                                  else None):
        raise ValueError(f"cannot restart: no checkpoint in {outdir}")
    if comm.rank == 0:
        outdir.mkdir(parents=True, exist_ok=True)
        (outdir / "snapshots").mkdir(exist_ok=True)
    comm.barrier()
    info = {"status": "running", "versions": versions(), "config": to_dict(cfg),
            "started": time.strftime("%Y-%m-%d %H:%M:%S"), "restarted": restart}
    if comm.rank == 0:
        atomic_write_text(outdir / "config.toml", to_toml(cfg, comments=True))
        atomic_write_json(outdir / "run.json", info)

    wall0 = time.perf_counter()
    solver = CoupledSolver(cfg, comm)
    tel = solver.telemetry
    n = solver.n_owned
    v = solver.electrics.v
    maps = ActivationMaps(n, v_rest=v.x.array[:n].copy())
    if restart:
        load_checkpoint(ckpt, solver, maps)
        info["restarted_from"] = solver.t
    else:
        with tel.phase("prepace"):
            prepace_cells(solver)
        maps = ActivationMaps(n, v_rest=v.x.array[:n].copy())
        with tel.phase("output"):
            write_dof_npz(outdir / "fields.npz", solver.Ve, comm, Ko=solver.cell.Ko,
                          f_atp=solver.cell.f_atp, cell_type=solver.cell.cell_type.astype(float))
    solver.check_finite()  # a NaN in the initial (or restarted) state stops before any step
    t0 = solver.t
    mode, t_max = ("a", t0) if restart else ("w", None)

    fields = {"v": v, "Ca_i": (solver.Ve, lambda: solver.cell.states[CAI])}
    if solver.mechanics is not None:
        fields |= {"T_A": solver.Ta_e, "lambda": (solver.Ve, solver.lam),
                   "dlambda_dt": (solver.Ve, solver.dlam)}
    probes = PointProbes({p.name: p.x for p in cfg.probes}, fields, path=outdir / "probes.csv",
                         comm=comm, mode=mode, t_max=t_max)
    ecg, ecg_csv = _make_ecg(solver, cfg, outdir, comm, mode, t_max)
    vtx, lam_fn = [], None
    if cfg.output.vtx_interval > 0:
        tag = f"_from{t0:g}ms" if restart else ""   # a restart never overwrites earlier frames
        elec = [v]
        if solver.mechanics is not None:
            lam_fn = fem.Function(solver.Ve, name="lambda")
            elec += [solver.Ta_e, lam_fn]
        vtx.append(VTXOutput(comm, outdir / f"v{tag}.bp", elec, cfg.output.vtx_interval))
        if solver.mechanics is not None:
            vtx.append(VTXOutput(comm, outdir / f"u{tag}.bp", [solver.mechanics.u],
                                 cfg.output.vtx_interval))
    snapshots = sorted(t for t in cfg.output.snapshots if t0 < t <= cfg.case.t_end or
                       (t == 0 and not restart))

    dt, t_end = cfg.case.dt, cfg.case.t_end
    nsteps = int(math.ceil(t_end / dt - 1e-9))
    every = max(1, int(round(cfg.output.interval / dt)))
    ck_every = (max(1, int(round(cfg.output.checkpoint_interval / dt)))
                if cfg.output.checkpoint_interval > 0 else None)
    show = _Progress(comm, t_end, progress)
    if progress and comm.rank == 0:
        print(f"emsolver: {cfg.case.name} ({cfg.case.scenario}), steps {solver.n}..{nsteps} of "
              f"{dt} ms, {solver.Ve.dofmap.index_map.size_global} electrical DOFs on "
              f"{comm.size} rank(s)", flush=True)

    def output(t):
        with tel.phase("output"):
            probes.sample(t)
            if ecg is not None:
                vals = ecg.compute()
                ecg_csv.append([t] + [vals[k] for k in ecg.names])
            if lam_fn is not None:
                lam_fn.x.array[:n] = solver.lam
                lam_fn.x.scatter_forward()
            for w in vtx:
                w.write(t)

    def checkpoint():
        with tel.phase("checkpoint"):
            save_checkpoint(ckpt, solver, maps, extra={"status": info["status"]})

    status = "finished"
    try:
        if not restart:
            output(0.0)
        v_prev = v.x.array[:n].copy()
        while solver.n < nsteps:
            t_prev = solver.t
            solver.remember()
            try:
                solver.step()
                solver.check_finite()
            except Exception as e:  # a failure: say when, keep the last good state
                solver.rewind()
                info["status"] = "diverged"
                checkpoint()
                if isinstance(e, SimulationDiverged):
                    msg = str(e)
                else:
                    msg = f"step {solver.n + 1} (t = {t_prev + dt:.4g} ms) failed: {e}"
                raise SimulationDiverged(f"{msg}; the last good state (t = {solver.t:.4g} ms, "
                                         f"step {solver.n}) is in {ckpt}") from e
            vn = v.x.array[:n]
            maps.update(t_prev, v_prev, solver.t, vn)
            v_prev[:] = vn
            if solver.n % every == 0 or solver.n == nsteps:
                output(solver.t)
            while snapshots and solver.t >= snapshots[0] - 1e-9:
                _snapshot(solver, outdir / "snapshots" / f"t{snapshots.pop(0):07.2f}.npz")
            if ck_every and solver.n % ck_every == 0 and solver.n < nsteps:
                checkpoint()
            show(solver.t)
        checkpoint()
    except SimulationDiverged as e:
        status = f"diverged: {e}"
        raise
    except KeyboardInterrupt:
        status = f"interrupted at t = {solver.t:.4g} ms"
        raise
    finally:
        for w in vtx:
            w.close()
        probes.close()
        if ecg_csv is not None:
            ecg_csv.close()
        with tel.phase("output"):
            maps.write(outdir / "maps.npz", solver.Ve, comm)
        summary = tel.summary(comm)
        info |= {"status": status, "t": solver.t, "steps": solver.n,
                 "wall_seconds": comm.allreduce(time.perf_counter() - wall0, op=MPI.MAX),
                 "timings": summary, "monodomain": dict(solver.electrics.timings),
                 "electrical_dofs": solver.Ve.dofmap.index_map.size_global}
        if comm.rank == 0:
            atomic_write_json(outdir / "run.json", info)
    table = tel.table(comm) if progress else ""   # collective: every rank takes part
    if progress and comm.rank == 0:
        print(f"done in {info['wall_seconds']:.1f} s; per phase (max over ranks):\n"
              f"{table}\nresults in {outdir}", flush=True)
    if cfg.output.plots:
        from .figures import plot_run
        plot_run(outdir, comm=comm)
    return info


def _make_ecg(solver, cfg, outdir, comm, mode="w", t_max=None):
    if not cfg.output.electrodes:
        return None, None
    from .ecg import PseudoECG
    e = cfg.electrics
    a0 = ufl.as_vector(np.asarray(cfg.tissue.fibre, float) / np.linalg.norm(cfg.tissue.fibre))
    D = e.sigma_t * ufl.Identity(cfg.dim) + (e.sigma_l - e.sigma_t) * ufl.outer(a0, a0)
    electrodes = {f"E{i + 1}": x for i, x in enumerate(cfg.output.electrodes)}
    ecg = PseudoECG(solver.electrics.v, D, electrodes, sigma_b=cfg.output.ecg_sigma_b)
    csv = CsvAppender(outdir / "ecg.csv", ["t"] + list(electrodes), comm, mode=mode, t_max=t_max)
    return ecg, csv


def _snapshot(solver, path):
    from .plotting import save_snapshot
    u = solver.u_e if solver.mechanics is not None else None
    with solver.telemetry.phase("output"):
        save_snapshot(path, solver.Ve, solver.electrics.v, u, t=solver.t)
