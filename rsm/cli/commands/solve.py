"""``rsm solve``: one run of the FE surrogate solver."""
from __future__ import annotations

import argparse
import contextlib
import dataclasses
import signal
import threading
import time

from ...errors import RsmInputError
from ...figures import save_figure, written_by_rsm
from ...io import make_parent
from ..common import add_force_option, add_json_option, check_overwrite, json_path, provenance, say, write_json_output
from .run import DEFAULT_TIMEOUT_S, _timeout

NAME = "solve"
HELP = "solve one picking motion with the FE surrogate solver"
DESCRIPTION = """\
Solve one picking motion: the end effector's axis at --angle-deg to the fruit axis, pulled
at --pull-mm-s and twisted at --twist-rad-s. Prints the status, the outcome (detached, stalk_broken or no_separation), the abscission force force_N
(largest resultant through the layer before separation) and the fracture time time_s.
--param KEY=VALUE overrides a parameter of solver/params.toml (repeatable).
Exit status: 0 when the run ends ok, no_load or no_separation, 1 when it failed or timed out
(--timeout-s, default 600 s), 2 for bad input."""


class _Timeout(BaseException):
    """Raised by the alarm; a BaseException, so the solver's own ``except Exception`` lets it through."""


ALARM_REPEAT_S = 0.05  # after the limit, the alarm fires again this often until it stops the body


@contextlib.contextmanager
def _time_limit(seconds: float | None):
    """Raise _Timeout in the body after ``seconds`` (SIGALRM, main thread only; no limit elsewhere, or
    with None).

    An exception raised by a signal handler lands in whatever Python code runs at that moment. If
    that is a finaliser (numba's llvmlite frees compiled objects in ``__del__``), Python prints it
    as "ignored" and carries on. So the alarm repeats every ALARM_REPEAT_S until one lands in the
    body. A body that ends after a swallowed alarm still raises _Timeout on the way out."""
    usable = seconds and hasattr(signal, "setitimer") and threading.current_thread() is threading.main_thread()
    if not usable:
        yield
        return
    expired = False

    def alarm(signum, frame):
        nonlocal expired
        expired = True
        raise _Timeout
    old = signal.signal(signal.SIGALRM, alarm)
    outer, started = signal.getitimer(signal.ITIMER_REAL), time.monotonic()   # a caller's own alarm, if any
    try:
        # set inside the try: a limit of a microsecond fires before the next statement, and the
        # finally must still turn the repeating timer off
        signal.setitimer(signal.ITIMER_REAL, seconds, ALARM_REPEAT_S)
        yield
    finally:
        while True:  # an alarm may still land here, before the timer is off
            try:
                signal.signal(signal.SIGALRM, signal.SIG_IGN)
                signal.setitimer(signal.ITIMER_REAL, 0)
                break
            except _Timeout:
                pass
        signal.signal(signal.SIGALRM, old)
        if outer[0] > 0:   # the caller's alarm goes on with the time it had left (at once if that is gone;
            # it may come late, by at most this limit: one process has one real-time timer)
            signal.setitimer(signal.ITIMER_REAL, max(outer[0] - (time.monotonic() - started), 1e-6), outer[1])
    if expired:
        raise _Timeout


def _param(text: str):
    if "=" not in text:
        raise argparse.ArgumentTypeError(f"{text!r} is not KEY=VALUE")
    key, value = text.split("=", 1)
    return key.strip(), value.strip()


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from solver.interface import FIDELITIES

    from ..params_options import add_params_options

    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.add_argument("--angle-deg", type=float, required=True, metavar="DEG", help="angle to the fruit axis, 0-180")
    parser.add_argument("--pull-mm-s", type=float, required=True, metavar="V", help="pull speed (mm/s, >= 0)")
    parser.add_argument("--twist-rad-s", type=float, required=True, metavar="W", help="twist speed (rad/s, >= 0)")
    parser.add_argument("--param", type=_param, action="append", default=[], metavar="KEY=VALUE",
                        help="override a solver parameter (repeatable)")
    add_params_options(parser)
    parser.add_argument("--fidelity", choices=FIDELITIES, default="default", help="mesh and step level")
    add_json_option(parser, "the result")
    add_force_option(parser, "an existing --json or --plot file that an earlier rsm solve did not write")
    parser.add_argument("--plot", metavar="PATH", help="write the force and torque histories as a PNG")
    parser.add_argument("--timeout-s", type=_timeout, default=DEFAULT_TIMEOUT_S, metavar="T",
                        help=f"stop the run after T seconds (status timeout, exit 1; default {DEFAULT_TIMEOUT_S:g}; "
                             f"none: no limit), e.g. when a --param makes the steps tiny")


def _overrides(pairs):
    out = {}
    for key, value in pairs:
        if key in out:  # as rsm run and a params file refuse it: the later one would win silently
            raise RsmInputError(f"--param {key} is given twice")
        if key == "mixed_mode_law":
            out[key] = value
            continue
        try:
            out[key] = float(value)
        except ValueError:
            raise RsmInputError(f"--param {key}: {value!r} is not a number") from None
    return out


def plot_history(result, title: str):
    """The force and torque histories of one run as a matplotlib Figure (not shown, no backend chosen)."""
    from ...figures import new_figure

    fig = new_figure(figsize=(6, 3.6))
    ax = fig.subplots()
    ax.plot(result.t_s, result.force_history_N, color="C0", label="force (N)")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("force through the layer (N)", color="C0")
    ax2 = ax.twinx()
    ax2.plot(result.t_s, result.torque_history_Nmm, color="C1", label="torque (N mm)")
    ax2.set_ylabel("torque (N mm)", color="C1")
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    return fig


def result_dict(result, inputs, params, fidelity) -> dict:
    return {"inputs": dataclasses.asdict(inputs), "fidelity": fidelity, "status": result.status,
            "outcome": result.outcome, "force_N": result.force_N, "time_s": result.time_s, "reason": result.reason,
            "energies_Nmm": result.energies_Nmm, "info": result.info,
            "t_s": list(result.t_s), "force_history_N": list(result.force_history_N),
            "torque_history_Nmm": list(result.torque_history_Nmm), "params": dataclasses.asdict(params)}


def files(args):
    """Inputs and outputs, for ``check_distinct_files``."""
    return {"--params": args.params, "--setups": args.setups}, {"--json": args.json, "--plot": args.plot}


def run(args) -> int:
    from solver import SOLVER_VERSION, LoadCase, load_params, simulate

    from ..params_options import base_overrides

    inputs = LoadCase(args.angle_deg, args.pull_mm_s, args.twist_rad_s)
    base, params_provenance = base_overrides(args, dataclasses.asdict(load_params()), load_params)
    params = load_params({**base, **_overrides(args.param)})
    json_path(args)
    if args.plot:
        check_overwrite(args.plot, args.force, written_by_rsm, "a figure rsm wrote")
    try:
        with _time_limit(args.timeout_s):
            result = simulate(inputs, params, args.fidelity)
    except _Timeout:  # recorded like rsm run records it: status timeout with its reason
        from solver import RunResult
        result = RunResult("timeout", reason=f"exceeded --timeout-s {args.timeout_s:g} s; the solver was stopped",
                           info={"fidelity": args.fidelity})
    data = result_dict(result, inputs, params, args.fidelity)
    data.update(**provenance(args), solver_version=SOLVER_VERSION)
    data.update(params_provenance)  # --params file and --setup
    if args.plot and result.t_s:
        fig = plot_history(result, f"angle {inputs.angle_deg:g} deg, pull {inputs.pull_mm_s:g} mm/s, "
                                   f"twist {inputs.twist_rad_s:g} rad/s: {result.status}")
        save_figure(fig, make_parent(args.plot), dpi=120)
    write_json_output(args, data)
    if result.status == "ok":
        say(args, f"status ok, outcome {result.outcome}: force_N = {result.force_N:.4g} N, time_s = {result.time_s:.4g} s "
                  f"(peak at {result.info['t_peak_s']:.4g} s, {result.info['steps']} steps, "
                  f"{result.info['wall_s']:.2f} s wall)")
        if "stabilised_from_s" in result.info:   # the solver's fallback through an instability (solver/README.md)
            say(args, f"  passed an instability at t = {result.info['stabilised_from_s']:.4g} s with viscous stabilisation "
                      f"(the neighbouring fidelity meets it at {result.info['stabilisation_onset_at_neighbour_s']:.4g} s): "
                      f"the dampers took {100 * result.info['stabilisation_share']:.3g}% of the external work, and dampers "
                      f"10x weaker give force and time within {100 * result.info['stabilisation_agreement']:.2g}%")
    else:
        say(args, f"status {result.status}: {result.reason}")
    return 1 if result.status in ("failed", "timeout") else 0
