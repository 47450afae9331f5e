"""The campaign loop: reuse what the store has, dispatch the rest, retry failures, record each run.

Runs are identified by their key, so rows of a design with identical inputs share one run.
The loop is the same for every executor; it keeps at most ``window`` runs in flight (claimed in
the store, so a second process on the same store waits for them instead of solving them again)
and records each finished attempt in its own transaction the moment it arrives.
"""
from __future__ import annotations

import math
import threading
import time
from collections import Counter, deque
from concurrent.futures import FIRST_COMPLETED, wait
from dataclasses import dataclass, field

from solver.interface import STATUSES

from .design import DesignFile
from .keys import canonical_inputs, canonical_json, run_key, sha256_text
from .solvers import SolverRef
from .store import LEASE_S, REUSABLE, RETRYABLE, RunMeta, RunStore
from .task import execute, make_task

KNOWN_STATUSES = tuple(STATUSES) + ("timeout",)
# --retries: the solver is deterministic, so a retry helps only a lost worker or a timeout on a
# loaded machine, and each may take the whole --timeout-s; --retries 1000000000 retried for good.
MAX_RETRIES = 100
HEARTBEAT_S = 10.0
POLL_S = 0.5


@dataclass(frozen=True)
class CampaignConfig:
    """How to solve: which solver with which parameters, at which fidelity, under which limits."""

    solver: SolverRef
    params: dict                      # full solver parameters (hashed into the key)
    overrides: dict = field(default_factory=dict)  # what --param changed (sent to the workers)
    fidelity: str = "default"
    timeout_s: float | None = None    # per attempt; None = no limit
    retries: int = 0                  # extra attempts for failed/timeout runs within this campaign


@dataclass(frozen=True)
class CampaignSummary:
    """What happened. Counts are over distinct runs (design rows with identical inputs share one)."""

    rows: tuple                 # the store row (dict) of each design row, in design order
    runs: int                   # distinct runs
    solved: int                 # distinct runs solved (to whatever status) by this campaign
    reused: int                 # distinct runs taken from the store without solving
    failed: int                 # distinct runs whose final status is failed or timeout
    statuses: dict              # final status -> number of distinct runs
    attempts: int               # solver attempts made by this campaign (retries included)
    wall_s: float


class NullProgress:
    def start(self, total: int, reused: int) -> None: ...
    def reuse(self, n: int) -> None: ...
    def finish(self, status: str) -> None: ...
    def close(self) -> None: ...


def _normalise(result: dict, output_names: tuple[str, ...]) -> dict:
    """Guard the store against a solver that breaks its contract: no made-up numbers."""
    status = result.get("status")
    if status not in KNOWN_STATUSES:
        return {**result, "status": "failed", "reason": f"the solver returned an unknown status {status!r}"}
    if status == "ok":
        outputs = result.get("outputs") or {}
        for name in output_names:
            value = outputs.get(name)
            if value is None or not math.isfinite(value):
                return {**result, "status": "failed", "outputs": {},
                        "reason": f"the solver returned status ok with {name} = {value!r}"}
    return result


class _Heartbeat(threading.Thread):
    """Renews this campaign's claims from its own connection, even while a serial run blocks."""

    def __init__(self, store: RunStore):
        super().__init__(daemon=True, name="rsm-run-heartbeat")
        self._path, self._owner = store.path, store.owner
        self._halt = threading.Event()

    def run(self) -> None:
        store = RunStore(self._path)
        store.owner = self._owner
        try:
            while not self._halt.wait(HEARTBEAT_S):
                store.heartbeat(LEASE_S)
        finally:
            store.close()

    def stop(self) -> None:
        self._halt.set()
        self.join(timeout=5)


def run_campaign(design: DesignFile, config: CampaignConfig, store: RunStore, executor,
                 progress=None, row_params=None) -> CampaignSummary:
    """Solve every row of ``design``. ``row_params`` (optional, one per design row): that row's
    ``(overrides, params)``, e.g. a sampled apple's, used instead of the config's (its key, the
    parameters sent to the worker and the ones the worker checks against)."""
    started = time.perf_counter()
    progress = progress or NullProgress()
    ref = config.solver
    if row_params is not None and len(row_params) != len(design.inputs):
        raise ValueError("row_params needs one (overrides, params) per design row")
    shared_json = canonical_json(config.params)

    keys, metas, inputs_of, params_of = [], {}, {}, {}
    for i, values in enumerate(design.inputs):
        inputs = canonical_inputs(values, ref.input_names)
        if row_params is None:
            overrides, params, params_json = config.overrides, config.params, shared_json
        else:
            overrides, params = row_params[i]
            params_json = canonical_json(params)
        key = run_key(inputs, params, config.fidelity, ref.spec, ref.version)
        keys.append(key)
        if key not in metas:
            metas[key] = RunMeta(key, canonical_json(inputs), params_json, config.fidelity, ref.spec, ref.version)
            inputs_of[key] = inputs
            params_of[key] = (overrides, sha256_text(params_json))
    distinct = list(metas)

    def task_for(key):
        overrides, params_sha = params_of[key]
        return make_task(key, inputs_of[key], overrides, params_sha, config.fidelity, ref.spec,
                         ref.loader_spec, ref.version, config.timeout_s)

    final: dict[str, dict] = {}
    reused: set[str] = set()
    solved: set[str] = set()
    waiting: dict[str, float] = {}        # run claimed by another live process -> when we noticed
    inflight: dict = {}                   # future -> run key
    tries: Counter = Counter()
    heartbeat = _Heartbeat(store)
    last_poll = 0.0
    clean_exit = False
    try:
        heartbeat.start()
        for key, row in store.get_many(distinct).items():
            if row["status"] in REUSABLE:
                final[key] = row
                reused.add(key)
        progress.start(len(distinct), len(reused))
        todo = deque(k for k in distinct if k not in final)
        while todo or inflight or waiting:
            while todo and len(inflight) < executor.window:
                key = todo.popleft()
                state = store.claim(key)
                if state == "done":
                    final[key] = store.get(key)
                    reused.add(key)
                    progress.reuse(1)
                elif state == "busy":
                    waiting.setdefault(key, time.time())
                else:
                    inflight[executor.submit(execute, task_for(key))] = key
            if inflight:
                done, _ = wait(list(inflight), timeout=POLL_S, return_when=FIRST_COMPLETED)
            else:
                done = ()
                time.sleep(POLL_S)
            for future in done:
                key = inflight.pop(future)
                try:
                    result = future.result()
                except Exception as exc:  # the executor lost the task (e.g. a Dask worker died)
                    result = {"status": "failed", "reason": f"executor: {type(exc).__name__}: {exc}".splitlines()[0]}
                result = _normalise(result, ref.output_names)
                tries[key] += 1
                retry = result["status"] in RETRYABLE and tries[key] <= config.retries
                row = store.record(metas[key], result, keep_claim=retry)
                if retry:
                    inflight[executor.submit(execute, task_for(key))] = key
                    continue
                final[key] = row
                solved.add(key)
                progress.finish(row["status"])
            if waiting and time.monotonic() - last_poll >= 1.0:
                last_poll = time.monotonic()
                for key, since in list(waiting.items()):
                    if not store.claim_is_free(key):
                        continue
                    del waiting[key]
                    row = store.get(key)
                    if row is not None and (row["status"] in REUSABLE or row["updated_at"] >= since):
                        final[key] = row  # the other process finished it: take its result
                        reused.add(key)
                        if row["status"] in REUSABLE:
                            progress.reuse(1)
                        else:
                            progress.finish(row["status"])
                    else:
                        todo.append(key)  # its owner died or gave up: solve it here
        clean_exit = True
    finally:
        if heartbeat.is_alive():
            heartbeat.stop()
        try:
            executor.shutdown(cancel=not clean_exit)
        finally:
            store.release()
            progress.close()

    statuses = Counter(final[k]["status"] for k in distinct)
    return CampaignSummary(
        rows=tuple(final[k] for k in keys),
        runs=len(distinct),
        solved=len(solved),
        reused=len(reused - solved),
        failed=sum(n for s, n in statuses.items() if s in RETRYABLE),
        statuses=dict(sorted(statuses.items())),
        attempts=sum(tries.values()),
        wall_s=time.perf_counter() - started,
    )
