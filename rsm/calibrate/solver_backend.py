"""The solver as a calibration predictor: every solve goes through ``rsm.runs``.

A batch of point requests is one campaign (``rsm.runs.run_campaign``), each request a row with
its own parameter set, with the store keyed by the hash of inputs, full parameters, fidelity and
solver version (requests that repeat a run share it). A rerun, or a second calibration on the
same store, therefore reuses every finished solve, and an interrupted calibration resumes from
the store. One executor (serial, local pool or Dask) serves every campaign of the calibration:
a campaign shuts its executor down when it ends, so each gets a view whose normal shut-down
keeps the solver hosts (or the Dask cluster) running; ``close()`` shuts it down for good.

Quantities: ``force_N`` and ``time_s`` from the run (status ok; None otherwise),
``failure_displacement_mm`` from the run's ``specimen_displacement_at_peak_mm`` (the stalk end
relative to the branch face at the peak, which ``rsm validate`` compares with the lab's failure
displacement) and ``peak_torque_Nmm`` from its info.
"""
from __future__ import annotations

from pathlib import Path
from typing import Callable

from solver.interface import INPUT_NAMES

from ..runs import CampaignConfig, RunStore, run_campaign
from ..runs.design import DesignFile
from ..runs.executors import make_executor
from ..runs.solvers import DEFAULT_SOLVER, build_params, resolve_solver

INFO_QUANTITIES = {"failure_displacement_mm": "specimen_displacement_at_peak_mm", "peak_torque_Nmm": "peak_torque_Nmm"}


class _KeptAlive:
    """An executor as one campaign sees it: a normal shut-down leaves it running for the next
    campaign; a cancelling one (the campaign was interrupted) shuts it down."""

    def __init__(self, executor):
        self._executor = executor
        self.slots, self.window = executor.slots, executor.window

    def submit(self, fn, *args):
        return self._executor.submit(fn, *args)

    def describe(self) -> dict:
        return self._executor.describe()

    def shutdown(self, cancel: bool = False) -> None:
        if cancel:
            self._executor.shutdown(cancel=True)


class SolverPredictor:
    """``predict(requests)`` by solving through ``rsm.runs`` (see the module docstring)."""

    quantities = frozenset({"force_N", "time_s", *INFO_QUANTITIES})

    def __init__(self, store: RunStore, executor_factory: Callable | None = None, solver: str = DEFAULT_SOLVER,
                 fidelity: str = "default", timeout_s: float | None = None, progress=None):
        self.store = store
        self._factory = executor_factory or (lambda: make_executor(workers=1))
        self._executor = None
        self.ref = resolve_solver(solver)
        self.fidelity, self.timeout_s, self.progress = fidelity, timeout_s, progress
        self.solved = self.reused = self.campaigns = 0

    def predict(self, requests):
        if not requests:
            return []
        # the whole batch is one campaign, each request a row with its own parameters: the
        # workers stay busy across parameter sets (one campaign per set waited for its slowest run
        # before the next began: a calibration's batches hold many sets of a few runs each)
        loaded: dict[tuple, tuple[dict, dict]] = {}
        row_params = []
        for params, _ in requests:
            pkey = tuple(sorted(params.items()))
            if pkey not in loaded:
                loaded[pkey] = build_params(self.ref, [], base=dict(pkey))
            row_params.append(loaded[pkey])
        inputs = tuple(dict(zip(INPUT_NAMES, map(float, point))) for _, point in requests)
        design = DesignFile(Path("<calibrate>"), INPUT_NAMES, tuple(tuple(repr(v) for v in d.values()) for d in inputs),
                            inputs)
        overrides, full = row_params[0]
        config = CampaignConfig(solver=self.ref, params=full, overrides=overrides, fidelity=self.fidelity,
                                timeout_s=self.timeout_s)
        if self._executor is None:
            self._executor = self._factory()
        summary = run_campaign(design, config, self.store, _KeptAlive(self._executor), self.progress,
                               row_params=row_params)
        self.campaigns += 1
        self.solved += summary.solved
        self.reused += summary.reused
        return [self._quantities(row) for row in summary.rows]

    def close(self) -> None:
        """Shut the executor down (its solver hosts, or the Dask cluster)."""
        if self._executor is not None:
            self._executor.shutdown()
            self._executor = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _quantities(self, row: dict) -> dict:
        if row["status"] != "ok":
            return {"force_N": None, "time_s": None, "failure_displacement_mm": None, "peak_torque_Nmm": None,
                    "status": row["status"], "reason": row.get("reason") or ""}
        info = self.store.info(row["run_key"])
        out = {"force_N": row["force_N"], "time_s": row["time_s"], "status": "ok"}
        for quantity, name in INFO_QUANTITIES.items():
            out[quantity] = info.get(name)
        return out
