"""The solver host: a child process that runs solver calls for one dispatcher thread.

Every executor (serial, local pool, Dask worker) runs the solver through a host rather than in
its own process, so that

- a run that exceeds its deadline is stopped by killing the host (a Python thread cannot be
  killed), and the next run gets a fresh host;
- a solver that crashes the interpreter becomes a ``failed`` run, not a dead campaign;
- BLAS and OpenMP are limited to one thread by environment variables set before numpy is
  imported in the host, whatever the dispatching process has imported already.

Protocol: length-prefixed pickles over the host's stdin/stdout. The host first answers
``("ready", info)`` (or ``("error", reason)``), then one ``("result", dict)`` per task.
Run as ``python -m rsm.runs.host_main SOLVER_SPEC LOADER_SPEC``.
"""
from __future__ import annotations

import os
import pickle
import select
import socket
import struct
import subprocess
import sys
import threading
import time

# Set in every host before numpy is imported: one BLAS/OpenMP thread per worker.
THREAD_ENV = {
    "OMP_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
    "BLIS_NUM_THREADS": "1",
    "VECLIB_MAXIMUM_THREADS": "1",
    "NUMEXPR_NUM_THREADS": "1",
}
STARTUP_TIMEOUT_S = 600.0  # importing numpy/scipy on a loaded machine; not counted in --timeout-s
_HEADER = struct.Struct("<Q")


class HostError(RuntimeError):
    """The host could not start (e.g. the solver module fails to import there)."""


def _write_all(fd: int, data: bytes) -> None:
    view = memoryview(data)
    while view:
        n = os.write(fd, view)
        view = view[n:]


def send(fd: int, obj) -> None:
    data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    _write_all(fd, _HEADER.pack(len(data)) + data)


def _read_exact(fd: int, n: int, deadline: float | None) -> bytes:
    chunks, got = [], 0
    while got < n:
        if deadline is not None:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise TimeoutError
            ready, _, _ = select.select([fd], [], [], remaining)
            if not ready:
                raise TimeoutError
        chunk = os.read(fd, min(n - got, 1 << 20))
        if not chunk:
            raise EOFError
        chunks.append(chunk)
        got += len(chunk)
    return b"".join(chunks)


def recv(fd: int, deadline: float | None = None):
    """One message; TimeoutError past ``deadline`` (monotonic seconds), EOFError if the peer is gone."""
    (n,) = _HEADER.unpack(_read_exact(fd, _HEADER.size, deadline))
    return pickle.loads(_read_exact(fd, n, deadline))


def _host_pythonpath() -> str:
    """The dispatcher's import path for the host, so it imports the same solver modules."""
    prefixes = {os.path.realpath(p) for p in (sys.prefix, sys.base_prefix, sys.exec_prefix)}
    extra = []
    for entry in sys.path:
        path = os.path.realpath(entry or os.getcwd())
        if not os.path.isdir(path) or any(path.startswith(p + os.sep) or path == p for p in prefixes):
            continue
        if path not in extra:
            extra.append(path)
    old = os.environ.get("PYTHONPATH", "")
    return os.pathsep.join(extra + ([old] if old else []))


def host_env() -> dict:
    env = dict(os.environ)
    env.update(THREAD_ENV)
    env["PYTHONPATH"] = _host_pythonpath()
    env["PYTHONHASHSEED"] = "0"  # nothing should depend on it; pin it anyway
    return env


def failure(status: str, reason: str, wall_s: float | None = None) -> dict:
    return {"status": status, "reason": reason, "outcome": "", "outputs": {}, "wall_s": wall_s,
            "t_s": [], "force_history_N": [], "torque_history_Nmm": [], "energies_Nmm": {}, "info": {},
            "worker": f"{socket.gethostname()}:{os.getpid()}"}


class SolverHost:
    """Parent side of one host process bound to one solver."""

    def __init__(self, solver_spec: str, loader_spec: str):
        self.solver_spec = solver_spec
        self.loader_spec = loader_spec
        self.proc: subprocess.Popen | None = None

    def alive(self) -> bool:
        return self.proc is not None and self.proc.poll() is None

    def start(self) -> None:
        self.kill()
        # A session of its own: a terminal's Ctrl-C goes to the dispatcher alone, which stops its
        # hosts; one that reached a host still starting up (before main ignores SIGINT) printed a
        # KeyboardInterrupt traceback. A host whose dispatcher dies exits by itself (_exit_with_parent).
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "rsm.runs.host_main", self.solver_spec, self.loader_spec],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, env=host_env(), close_fds=True, start_new_session=True)
        try:
            kind, info = recv(self.proc.stdout.fileno(), time.monotonic() + STARTUP_TIMEOUT_S)
        except (TimeoutError, EOFError):
            self.kill()
            raise HostError(f"the solver host for {self.solver_spec} did not start") from None
        if kind != "ready":
            self.kill()
            raise HostError(str(info))

    def solve(self, task: dict, timeout_s: float | None) -> dict:
        """Run one task; returns the result dict (status ``timeout``/``failed`` on trouble)."""
        if not self.alive():
            self.start()
        try:
            send(self.proc.stdin.fileno(), ("solve", task))
        except OSError:  # the host died between tasks: start a fresh one, once
            self.start()
            send(self.proc.stdin.fileno(), ("solve", task))
        started = time.monotonic()
        deadline = started + timeout_s if timeout_s else None
        try:
            kind, result = recv(self.proc.stdout.fileno(), deadline)
        except TimeoutError:
            self.kill()
            return failure("timeout", f"exceeded --timeout-s {timeout_s:g} s; the solver was stopped",
                           time.monotonic() - started)
        except EOFError:
            code = self.proc.wait()
            self.proc = None
            return failure("failed", f"the solver process died (exit code {code})", time.monotonic() - started)
        return result

    def close(self) -> None:
        """Ask the host to exit (end of input) and reap it."""
        if self.proc is None:
            return
        try:
            self.proc.stdin.close()
            self.proc.wait(timeout=5)
        except (OSError, subprocess.TimeoutExpired):
            pass
        self.kill()

    def kill(self) -> None:
        if self.proc is None:
            return
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait()
        for stream in (self.proc.stdin, self.proc.stdout):
            try:
                stream.close()
            except OSError:
                pass
        self.proc = None


# One host per (thread, solver) in this process; all of them, so shutdown can stop them.
_local = threading.local()
_all_hosts: list[SolverHost] = []
_all_lock = threading.Lock()


def host_for(solver_spec: str, loader_spec: str) -> SolverHost:
    hosts = getattr(_local, "hosts", None)
    if hosts is None:
        hosts = _local.hosts = {}
    host = hosts.get((solver_spec, loader_spec))
    if host is None:
        host = hosts[(solver_spec, loader_spec)] = SolverHost(solver_spec, loader_spec)
        with _all_lock:
            _all_hosts.append(host)
    return host


def close_all(kill: bool = False) -> None:
    with _all_lock:
        hosts = list(_all_hosts)
    for host in hosts:
        host.kill() if kill else host.close()


# ---------------------------------------------------------------- the host process itself

def _plain(obj):
    """Solver output -> plain picklable, JSON-able data (numpy scalars and arrays included)."""
    if isinstance(obj, dict):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if hasattr(obj, "tolist"):  # numpy arrays and scalars
        return _plain(obj.tolist())
    if isinstance(obj, bool) or obj is None or isinstance(obj, (int, str)):
        return obj
    if isinstance(obj, float):
        return obj
    return str(obj)


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0]}" if text else type(exc).__name__


def _field(result, name: str, default=None):
    """``name`` of a solver's result, an object with attributes or a mapping."""
    if isinstance(result, dict):
        return result.get(name, default)
    return getattr(result, name, default)


def _number_or_none(value):
    return None if value is None else float(value)


def _run_task(task: dict, simulate, loader, version: str, io, param_cache: dict) -> dict:
    """Solve one task with the solver's function ``simulate``; ``io`` (a SolverIO) names its
    inputs and outputs and makes its input argument."""
    from .keys import canonical_json, sha256_text
    from .solvers import params_to_dict

    worker = f"{socket.gethostname()}:{os.getpid()}"
    if task["solver_version"] != version:
        return failure("failed", f"the worker has solver version {version}, the campaign {task['solver_version']}")
    overrides_text = canonical_json(task["params_overrides"])
    if overrides_text not in param_cache:
        try:
            params = loader(task["params_overrides"] or None)
            param_cache[overrides_text] = (params, sha256_text(canonical_json(params_to_dict(params))))
        except Exception as exc:
            return failure("failed", f"loading solver parameters: {_one_line(exc)}")
    params, params_sha = param_cache[overrides_text]
    if params_sha != task["params_sha"]:
        return failure("failed", "the worker's solver parameters differ from the campaign's (different install?)")
    started = time.perf_counter()
    try:
        result = simulate(io.make_inputs(**task["inputs"]), params, fidelity=task["fidelity"])
    except Exception as exc:  # any solver error is this run's failure, recorded with its reason
        return failure("failed", _one_line(exc), time.perf_counter() - started)
    wall_s = time.perf_counter() - started
    try:
        out = {
            "status": str(_field(result, "status")),
            "reason": str(_field(result, "reason") or ""),
            "outcome": str(_field(result, "outcome") or ""),   # a solver without outcomes reports ""
            "outputs": {name: _number_or_none(_field(result, name)) for name in io.output_names},
            "wall_s": wall_s,
            # histories, energies and info are optional: a solver without them reports none
            **{name: _plain(_field(result, name) or []) for name in ("t_s", "force_history_N", "torque_history_Nmm")},
            "energies_Nmm": _plain(_field(result, "energies_Nmm") or {}),
            "info": _plain(_field(result, "info") or {}),
            "worker": worker,
        }
    except (TypeError, ValueError) as exc:  # an output that is not a number: the solver broke its contract
        return failure("failed", f"the solver's result: {_one_line(exc)}", wall_s)
    return out


def _exit_with_parent(parent: int) -> None:
    """If the dispatching process dies (even by SIGKILL), stop at once rather than finish the run."""
    def watch():
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(0)
    threading.Thread(target=watch, daemon=True, name="rsm-host-watchdog").start()


def main(argv: list[str]) -> int:
    import signal

    solver_spec, loader_spec = argv
    # Ctrl-C reaches the whole process group: the dispatcher handles it and stops its hosts.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _exit_with_parent(os.getppid())
    out_fd = os.dup(1)
    os.dup2(2, 1)  # anything the solver prints goes to stderr, not into the protocol stream
    sys.stdout = sys.stderr
    in_fd = sys.stdin.fileno()
    try:
        from .solvers import load_callable, solver_io, solver_version
        simulate = load_callable(solver_spec)
        loader = load_callable(loader_spec)
        version = solver_version(solver_spec)
        io = solver_io(solver_spec)
    except Exception as exc:
        send(out_fd, ("error", f"solver host: {_one_line(exc)}"))
        return 1
    send(out_fd, ("ready", {"pid": os.getpid(), "solver_version": version}))
    cache: dict = {}
    while True:
        try:
            kind, task = recv(in_fd)
        except EOFError:
            return 0
        result = _run_task(task, simulate, loader, version, io, cache)
        try:
            send(out_fd, ("result", result))
        except BrokenPipeError:
            return 0

