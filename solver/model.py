"""The FE surrogate solver: ``simulate(inputs, params, fidelity) -> RunResult``.

Quasi-static, displacement-controlled time integration of the branch-stalk-fruit system
(solver.structure) under the gripped fruit's prescribed rigid motion: from t = 0 the fruit
translates along the end-effector axis d (through its centre, at ``angle_deg`` to the fruit
axis and ``azimuth_deg`` about it from the branch axis) at ``pull_mm_s`` and rotates about
d at ``twist_rad_s``. With ``fruit_tilt_free`` (default) the fruit's tilt is free (``_Drive``:
a gripper pulled through a wire rope transmits no moment); otherwise all six degrees of freedom
of the stalk's lower end follow the rigid fruit.

Failure after the peak is unstable under displacement control; the paper's viscous
regularisation of damage (Eq. 10, eta = ``viscosity_s``) makes each increment well posed, and
adaptive steps (cut on Newton failure or a large damage increment, grown after easy steps)
carry the solution through the snap-back. Each step is solved by Newton's method with the
consistent tangent (analytic, equal to the complex-step derivative of the element forces to
round-off), in one compiled call per step (kernels.newton) for systems of beams and the layer.

The time loop (``_run``) delegates by job: ``_StepControl`` chooses and checks the step size,
``_newton`` solves one step, ``_Bookkeeping`` keeps the energy ledger, the histories and the
peak, and builds the RunResult.
"""
from __future__ import annotations

import math
import time
import warnings

import numpy as np
import scipy.sparse
from scipy.sparse.csgraph import reverse_cuthill_mckee

from . import elements, exact, kernels
from .interface import FIDELITIES, LoadCase, RunResult, SolverInputError
from .layer import resultant
from .outcome import stalk_section_failed
from .params import SolverParams, load_params
from .rotations import expm
from .stabilisation import ViscousStabiliser
from .structure import assemble, build, initial_state

__all__ = ["SolverParams", "load_params", "simulate", "pull_direction"]

MAX_NEWTON = 12
MAX_STEPS = 40000
MAX_HISTORY = 4000
USE_FUSED = True    # False: the Python Newton loop over ElementGroup.evaluate (the same numbers; tests compare)


def pull_direction(angle_deg: float, azimuth_deg: float) -> np.ndarray:
    """Unit vector of the end-effector axis, away from the branch (fruit axis is -z, branch is x)."""
    th, ph = math.radians(angle_deg), math.radians(azimuth_deg)
    return np.array([math.sin(th) * math.cos(ph), math.sin(th) * math.sin(ph), -math.cos(th)])


_NO_K = np.zeros((0, 0))


class _Fail(Exception):
    """A run that cannot go on; ``stabilised_from_s``: when the dampers first came on, if they did."""

    def __init__(self, message, stabilised_from_s=None):
        super().__init__(message)
        self.stabilised_from_s = stabilised_from_s


def _tilt_basis(d: np.ndarray) -> np.ndarray:
    """Columns (d, p, q): d the unit pull direction, p and q unit vectors across it, right-handed.
    p is the x axis (the y axis when d is within ~25 deg of x) made orthogonal to d, by
    Gram-Schmidt in exact.dot's correctly rounded arithmetic, so the basis is the same on
    every machine (a LAPACK QR's round-off depends on the BLAS kernels)."""
    e = np.array([1.0, 0.0, 0.0]) if abs(d[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    p = e - exact.dot(e, d) * d
    p = p / exact.norm(p)
    basis = np.empty((3, 3))
    basis[:, 0], basis[:, 1], basis[:, 2] = d, p, np.cross(d, p)
    return basis


class _Drive:
    """The gripper's prescribed motion and the degrees of freedom it fixes.

    Prescribed tilt (default): all six DOFs of the stalk's lower end S follow the rigid fruit.
    Free tilt: the fruit's centre C (joined to S by a rigid link) translates along d and spins
    about d; its rotation DOFs are expressed in the basis (d, p, q), only the spin about d is
    prescribed and the two tilts are free.
    """

    def __init__(self, sysm, d, v, w):
        self.sysm, self.d, self.v, self.w = sysm, d, v, w
        self.free_tilt = sysm.node_c is not None
        n = sysm.node_c if self.free_tilt else sysm.node_s
        if sysm.drive_node is not None:    # an effect's node between the gripper and the fruit
            n = sysm.drive_node
        self.node = n
        fixed = np.zeros(sysm.ndof, bool)
        for m in sysm.fixed_nodes:
            fixed[6 * m:6 * m + 6] = True
        if self.free_tilt:
            fixed[6 * n:6 * n + 4] = True          # translation and the spin about d
            self.dofs = np.arange(6 * n, 6 * n + 4)
            self.basis = _tilt_basis(d)
            self.tg = True
            self.rows = np.arange(6 * n + 3, 6 * n + 6)
        else:
            fixed[6 * n:6 * n + 6] = True
            self.dofs = np.arange(6 * n, 6 * n + 6)
            self.tg = None
        self.free = np.flatnonzero(~fixed)
        self._k = np.zeros((sysm.ndof, sysm.ndof))   # the tangent's buffer: each assembly overwrites it
        self.shift = None                            # the driven node's settled offset (settle())
        self._inc = np.zeros(sysm.ndof)                # _apply's buffer
        self._spin_h, self._spin_r = None, None
        self.fused = elements.fuse(sysm.elements)   # the compiled Newton solve, when it applies
        self._f = np.zeros(sysm.ndof)
        self._row0 = int(self.rows[0]) if self.tg is not None else 0
        self._basis = self.basis if self.tg is not None else np.eye(3)

    def start_from(self, st):
        """The gripper takes hold of the fruit where it hangs in ``st`` (after settle())."""
        self.shift = st.x[self.node] - self.sysm.x0[self.node]

    def prescribe(self, trial, com, t_new, h):
        """Move the driven node to time t_new; returns the increment of its driven DOFs."""
        sysm, d, v, w = self.sysm, self.d, self.v, self.w
        c0 = sysm.fruit_centre_mm
        n = self.node
        if self.shift is not None:
            c0 = c0 + self.shift
        if self.free_tilt:
            x = c0 + d * (v * t_new)
            if w != 0:   # (exp(0) = I exactly: a pure pull skips the Rodrigues formula)
                trial.r[n] = exact.matmul(self._spin(h), com.r[n])
            else:
                trial.r[n] = com.r[n]
            inc = np.concatenate([x - com.x[n], [w * h]])
        else:
            rot = expm(d * (w * t_new))
            x = c0 + d * (v * t_new) + exact.matvec(rot, sysm.x0[n] - sysm.fruit_centre_mm)
            trial.r[n] = rot
            inc = np.concatenate([x - com.x[n], d * (w * h)])
        trial.x[n] = x
        return inc

    def _spin(self, h):
        """exp([d w h]x), remembered for the last step size (most steps repeat it)."""
        if h != self._spin_h:
            self._spin_h, self._spin_r = h, expm(self.d * (self.w * h))
        return self._spin_r

    def assemble(self, trial, com, dt, tangent=True):
        if self.fused is not None and USE_FUSED:   # (the compiled path's types and numbers)
            bs, lay, ex, ep, alpha = self.fused.args(com.history)
            kernels.assemble_system(trial.x, trial.r, bs, self.fused.seg, lay, ex, float(dt), tangent, self._f,
                                    self._k, self._row0, self._basis, self.tg is not None, ep, alpha,
                                    *self.fused.buffers())
            return self._f.copy(), (self._k if tangent else None), self.fused.outputs()
        f, k, out = assemble(self.sysm, trial, com, dt, tangent=tangent, k_out=self._k if tangent else None)
        if self.tg is not None:   # only node C's rotation block changes basis
            kernels.change_basis(f, k if k is not None else _NO_K, int(self.rows[0]), self.basis, k is not None)
        return f, k, out

    def to_global(self, inc):
        if self.tg is None:
            return inc
        inc = inc.copy()
        inc[self.rows] = np.einsum("ij,j->i", self.basis, inc[self.rows])
        return inc

    def from_global(self, inc):
        if self.tg is None:
            return inc
        inc = inc.copy()
        inc[self.rows] = np.einsum("ji,j->i", self.basis, inc[self.rows])
        return inc


def _apply(st, du, nodes_free_dof, drive):
    """Add the free-DOF increment du: translations, and spins R <- exp([w]x) R."""
    kernels.apply_free(st.x, st.r, np.ascontiguousarray(du, dtype=float), 1.0, nodes_free_dof, drive._inc, drive._row0,
                       drive._basis, drive.tg is not None)


class _LinearSolver:
    """LU of the free-free tangent as a band matrix (kernels.band_lu), in a reverse
    Cuthill-McKee order of the free DOFs computed once from the element groups' connectivity.

    The system is a tree of short beams (bandwidth ~ two nodes in that order), so a band LU is
    O(n b^2) with no interpreter or sparse-format overhead; pivoting is partial within the band,
    as LAPACK's gbtrf. It starts no BLAS threads, which thrash when campaign workers share cores.
    """

    def __init__(self, sysm, free):
        n_nodes = sysm.n_nodes
        rows, cols = [], []
        for grp in sysm.elements:
            for el in np.asarray(grp.dofs).reshape(len(grp.dofs), -1) // 6:
                el = np.unique(el)
                rows.extend(np.repeat(el, el.size))
                cols.extend(np.tile(el, el.size))
        conn = scipy.sparse.coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n_nodes, n_nodes)).tocsr()
        conn = conn + scipy.sparse.identity(n_nodes, format="csr")
        node_order = reverse_cuthill_mckee(conn.tocsr(), symmetric_mode=True)
        rank = np.empty(n_nodes, int)
        rank[node_order] = np.arange(n_nodes)
        key = rank[free // 6] * 6 + free % 6
        self.perm = np.argsort(key, kind="stable")          # position in the band order -> index in free
        self.index = np.ascontiguousarray(free[self.perm], dtype=np.int64)
        pattern = np.asarray(conn.todense()) > 0
        node_of = self.index // 6
        nz = pattern[np.ix_(node_of, node_of)]
        i, j = np.nonzero(nz)
        self.kl = int(max(0, (i - j).max()))
        self.ku = int(max(0, (j - i).max()))
        self.piv = np.zeros(len(free), np.int64)
        self._a = np.empty((len(free), len(free)))
        self.lu = None

    def factor(self, k):
        a = self._a   # (reused: the factors of the last tangent are all that is kept)
        self.lu = a if kernels.band_factor(k, self.index, a, self.kl, self.ku, self.piv) else None
        return self.lu is not None

    def solve(self, rhs):
        b = np.ascontiguousarray(rhs[self.perm])
        kernels.band_solve(self.lu, self.kl, self.ku, self.piv, b)
        out = np.empty_like(b)
        out[self.perm] = b
        return out


def _newton(drive, trial, com, dt, free, scale, tol, reuse_below, lin):
    """Solve one step in place; returns (converged, iterations, f, out).

    Newton with the consistent tangent. Once the residual is below ``reuse_below`` the last
    factorised tangent is kept (residual-only assemblies, a fresh tangent whenever an
    iteration fails to cut the residual tenfold). A step that raises the residual is halved
    (up to three times), and the iteration stops early when it stagnates (damage or plastic
    loading/unloading flipping between iterations), so the caller can cut the time step.
    """
    if drive.fused is not None and USE_FUSED:
        return _newton_fused(drive, trial, com, dt, free, scale, tol, reuse_below, lin)
    f, k, out = drive.assemble(trial, com, dt)
    norm = _norm(f, free, scale)
    history = [norm]
    for it in range(1, MAX_NEWTON + 1):
        if norm <= tol:
            return True, it - 1, f, out
        if not math.isfinite(norm) or norm > 1e9:
            return False, it, None, None
        if k is not None and not lin.factor(k):
            return False, it, None, None
        du = lin.solve(-f[free])
        if not np.all(np.isfinite(du)):
            return False, it, None, None
        base_x, base_r = trial.x.copy(), trial.r.copy()
        step = 1.0
        cheap = norm < reuse_below
        for _ in range(4):
            _apply(trial, step * du, free, drive)
            f_new, k_new, out_new = drive.assemble(trial, com, dt, tangent=not cheap)
            norm_new = _norm(f_new, free, scale)
            if norm_new < norm or it == 1 or step < 0.2:
                break
            trial.x[:], trial.r[:] = base_x, base_r
            step *= 0.5
        if cheap and norm_new > 0.1 * norm and norm_new > tol:
            f_new, k_new, out_new = drive.assemble(trial, com, dt, tangent=True)
        f, k, out, norm = f_new, k_new, out_new, norm_new
        history.append(norm)
        if it >= 4 and norm > 0.5 * history[-3]:
            return False, it, None, None
    return (norm <= tol), MAX_NEWTON, f, out


def _newton_fused(drive, trial, com, dt, free, scale, tol, reuse_below, lin):
    """_newton in one compiled call (kernels.newton), for a system of beam groups and the layer."""
    fused = drive.fused
    bs, lay, ex, ep, alpha = fused.args(com.history)
    ok, its = kernels.newton(trial.x, trial.r, bs, fused.seg, lay, ex, float(dt), free, scale, float(tol),
                             float(reuse_below), MAX_NEWTON, drive._row0, drive._basis, drive.tg is not None,
                             drive._f, drive._k, lin.index, lin.perm, lin._a, lin.kl, lin.ku, lin.piv, drive._inc,
                             ep, alpha, *fused.buffers())
    if not ok:
        return False, its, None, None
    return True, its, drive._f.copy(), fused.outputs()


def _norm(f, free, scale):
    """max |f[free]| * scale (NaN if any entry is NaN; an overflow shows up as a non-finite norm)."""
    return kernels.max_scaled(f, free, scale)


def simulate(inputs: LoadCase, params: SolverParams | None = None, fidelity: str = "default") -> RunResult:
    """Run one picking motion; never raises for numerical trouble (status ``failed``), but raises
    SolverInputError for inputs no model can be built from (e.g. two effects that do not combine)."""
    if not isinstance(inputs, LoadCase):
        raise SolverInputError(f"inputs must be a LoadCase, not {type(inputs).__name__}")
    if fidelity not in FIDELITIES:
        raise SolverInputError(f"fidelity {fidelity!r} is not one of {', '.join(FIDELITIES)}")
    p = load_params() if params is None else params
    if not isinstance(p, SolverParams):
        raise SolverInputError("params must be a SolverParams (see solver.load_params)")
    if inputs.pull_mm_s == 0 and inputs.twist_rad_s == 0:
        return RunResult("no_load", reason="both speeds are zero: the fruit is not moved",
                         info={"fidelity": fidelity})
    wall = time.perf_counter()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")   # singular or ill-conditioned solves surface as non-convergence
            result = _run(inputs, p, fidelity)
            if "stabilised_from_s" in result.info:   # the dampers came on: is the result theirs, or the mesh's?
                neighbour = NEIGHBOUR_FIDELITY[fidelity]
                result = _confirmed(result, _attempt(inputs, p, fidelity, STABILISATION_FORCE_SHARE / 10),
                                    neighbour, _attempt(inputs, p, neighbour))
    except _Fail as exc:
        result = RunResult("failed", reason=str(exc), info={"fidelity": fidelity})
    except SolverInputError:   # bad input, not numerical trouble: rsm solve and validate exit 2 on it
        raise
    except Exception as exc:  # noqa: BLE001 - the contract: numerical trouble is a status, never an exception
        result = RunResult("failed", reason=f"{type(exc).__name__}: {exc}".splitlines()[0], info={"fidelity": fidelity})
    result.info["wall_s"] = round(time.perf_counter() - wall, 4)
    return result


class _StepControl:
    """Step sizes: the fidelity's limits (scaled by ``step_scale``), the checks an accepted
    Newton solution must still pass (damage increment, spring-back travel), and the next step."""

    def __init__(self, p, fid, v, w):
        self.v, self.w = v, w
        self.dt_max = p.step_scale * min(fid["du_mm"] / v if v > 0 else math.inf,
                                         fid["dphi_rad"] / w if w > 0 else math.inf)
        self.dt_min = 1e-9 * self.dt_max
        self.dd_max = fid["dd"] * min(1.0, p.step_scale)
        self.travel_max = fid["travel_mm"] * p.step_scale
        self.turn_max = fid["turn_rad"] * p.step_scale
        self.r_fruit = 0.5 * p.fruit_axial_diameter_mm
        self.dt = self.dt_max
        self.dt_stabilised = 1e-3 * self.dt_max   # the first step with the dampers on

    def at_floor(self, h):
        """True when the next cut would take the step below the floor."""
        return h * 0.25 < self.dt_min

    def after_failed_newton(self, h, t):
        self.dt = h * 0.25
        if self.dt < self.dt_min:
            raise _Fail(f"Newton did not converge at t = {t:.6g} s (step {h:.3g} s)")

    def damage_increment(self, com, out_layer):
        return float(np.max(out_layer.dv - com.history["layer"]["dv"]))

    def too_far(self, h, ddv, com, trial, inc):
        """A smaller step (dt set) if the step changed the damage or moved a node too much, else False
        (``inc``: the step's generalised increment, _increment(com, trial))."""
        if ddv > self.dd_max and h > 1e-6 * self.dt_max:
            self.dt = h * max(0.1, 0.8 * self.dd_max / ddv)
            return True
        # the stalk springs back (and untwists) after separation: limit how far any node moves
        # beyond what the fruit's own rigid motion carries it
        v, w = self.v, self.w
        rigid = (v + w * self.r_fruit) * h
        inc = inc.reshape(-1, 6)
        travel = float(np.max(np.abs(trial.x - com.x))) / (self.travel_max + 1.5 * rigid)
        turn = float(np.max(np.abs(inc[:, 3:]))) / (self.turn_max + 1.5 * w * h)
        if max(travel, turn) > 1 and h > 1e-6 * self.dt_max:
            self.dt = h * max(0.1, 0.8 / max(travel, turn))
            return True
        return False

    def after_accepted(self, h, its, ddv):
        dt, dt_max = self.dt, self.dt_max
        if its <= 3:
            dt = min(h * 1.5, dt_max)
        elif its >= 8:
            dt = h * 0.5
        else:
            dt = min(max(dt, h), dt_max)
        if ddv > 0.25 * self.dd_max:  # damage is evolving: aim the next step at ~0.8 dd_max
            dt = min(dt, h * 0.8 * self.dd_max / ddv)
        self.dt = dt


class _Bookkeeping:
    """The energy ledger, the force/torque histories, the peak, the counters, and the result."""

    def __init__(self, sysm, drive, p, fidelity, v, w):
        self.sysm, self.drive, self.p, self.fidelity, self.v, self.w = sysm, drive, p, fidelity, v, w
        self.ledger = {"external": 0.0, "plastic": 0.0, "dissipated": 0.0, "viscous": 0.0}
        self.hist_t, self.hist_f, self.hist_m = [0.0], [0.0], [0.0]
        self.steps = self.rejected = self.newton = 0
        self.t_peak = self.f_peak = self.spec_peak = 0.0
        self.stalk_broken = False   # set by accept (solver.outcome's criterion)
        self.elastic0 = None     # stored energy when the drive starts (a settled state), else none
        self._y = np.ascontiguousarray(sysm.layer.y_mm, dtype=float)
        self._w = np.ascontiguousarray(sysm.layer.w_mm2, dtype=float)
        self._fm = np.empty(6)     # the layer's resultant force and moment (kernels.layer_resultant)

    def start(self, com, out):
        """The drive starts from a settled, loaded state: its layer force is the history's first
        point, and the energies count from its stored energy."""
        force, moment = resultant(self.sysm.layer, out["layer"].traction)
        self.hist_f[0], self.hist_m[0] = exact.norm(force), exact.norm(moment)
        self.elastic0 = float(sum(grp.stored_energy(out[grp.name]) for grp in self.sysm.elements))

    def accept(self, com, f_com, out_com, trial, f, out, du_s, t):
        """Book an accepted step from (com, f_com, out_com) to (trial, f, out) ending at time t."""
        sysm = self.sysm
        sdofs = self.drive.dofs
        self.ledger["external"] += 0.5 * exact.dot(f_com[sdofs] + f[sdofs], du_s)   # trapezoid in time
        for grp in sysm.elements:
            for name, value in grp.dissipation(out_com[grp.name], out[grp.name], com.history[grp.name]).items():
                self.ledger[name] = self.ledger.get(name, 0.0) + value
        self.steps += 1
        kernels.layer_resultant(self._y, self._w, out["layer"].traction, self._fm)
        fmag, mmag = exact.norm(self._fm[:3]), exact.norm(self._fm[3:])
        self.hist_t.append(t)
        self.hist_f.append(fmag)
        self.hist_m.append(mmag)
        if fmag > self.f_peak:
            self.f_peak, self.t_peak = fmag, t
            self.spec_peak = _specimen_displacement(sysm, trial)
        stalk = out.get("stalk") if isinstance(out, dict) else None
        if stalk is not None and stalk_section_failed(stalk.sigma, self.p.stalk_failure_stress_MPa):
            self.stalk_broken = True

    def result(self, status, t, com, out):
        sysm, p, v, w = self.sysm, self.p, self.v, self.w
        elastic = float(sum(grp.stored_energy(out[grp.name]) for grp in sysm.elements))
        if self.elastic0 is not None:   # the change since the drive took hold
            elastic -= self.elastic0
        dissipation = {k: val for k, val in self.ledger.items() if k != "external"}
        energies = {"external": self.ledger["external"], "elastic": elastic, **dissipation}
        balance = energies["external"] - (elastic + sum(dissipation.values()))
        ht, hf, hm = self.hist_t, self.hist_f, self.hist_m
        idx = list(range(len(ht)))
        if len(idx) > MAX_HISTORY:
            ipk = int(np.argmax(hf))
            sel = set(np.linspace(0, len(ht) - 1, MAX_HISTORY - 1).round().astype(int).tolist()) | {ipk}
            idx = sorted(sel)
        dv = com.history["layer"]["dv"]
        ep = com.history["stalk"]["ep"]
        info = {
            "fidelity": self.fidelity, "steps": self.steps, "rejected_steps": self.rejected,
            "newton_iterations": self.newton,
            "t_peak_s": self.t_peak, "displacement_at_peak_mm": v * self.t_peak, "displacement_at_end_mm": v * t,
            "specimen_displacement_at_peak_mm": self.spec_peak,
            "rotation_at_end_rad": w * t, "peak_torque_Nmm": float(max(hm)),
            "energy_balance_error_Nmm": balance,
            "max_damage": float(dv.max()), "min_damage": float(dv.min()),
            "max_plastic_strain": float(np.abs(ep).max()),
            "n_section_points": int(sysm.layer.w_mm2.size), "n_dofs": sysm.ndof,
        }
        _check_finite(energies, info, hf, hm)
        common = dict(t_s=tuple(float(ht[i]) for i in idx), force_history_N=tuple(float(hf[i]) for i in idx),
                      torque_history_Nmm=tuple(float(hm[i]) for i in idx), energies_Nmm=energies, info=info)
        if status == "ok":
            outcome = "stalk_broken" if self.stalk_broken else "detached"
            info["stalk_broken"] = self.stalk_broken
            return RunResult("ok", force_N=float(self.f_peak), time_s=float(t), outcome=outcome, **common)
        return RunResult(status, outcome="no_separation", reason=f"the layer has not separated within t_max_s = {p.t_max_s:g} s "
                                        f"(largest damage {dv.max():.3f})", **common)


def _check_finite(energies: dict, info: dict, forces, torques) -> None:
    """A result with a NaN or an infinity in it is no result: parameters far outside their physical
    range (a penalty_alpha of 1e-300, a modulus of 1e-300 MPa) make 0/0 in the layer's energies while
    the run still ends; it would pass for a pick that did not separate."""
    bad = [f"energies_Nmm.{k}" for k, x in energies.items() if not math.isfinite(x)]
    bad += [f"info.{k}" for k, x in info.items() if isinstance(x, float) and not math.isfinite(x)]
    bad += [name for name, h in (("the force", forces), ("the torque", torques)) if not np.all(np.isfinite(h))]
    if bad:
        raise _Fail(f"the solution is not finite ({', '.join(bad)}): the parameters make the model singular")


def _run(inputs: LoadCase, p: SolverParams, fidelity: str, damper_share: float = None) -> RunResult:
    damper_share = STABILISATION_FORCE_SHARE if damper_share is None else damper_share
    sysm = build(p, fidelity, case=inputs)
    v, w = float(inputs.pull_mm_s), float(inputs.twist_rad_s)
    d = pull_direction(inputs.angle_deg, p.azimuth_deg)
    drive = _Drive(sysm, d, v, w)
    free = drive.free
    lin = _LinearSolver(sysm, free)
    r_s = 0.5 * p.stalk_diameter_mm
    scale = scale_of(sysm, r_s)[free]
    f_ref = p.layer_normal_strength_MPa * sysm.section_area_mm2
    tol = p.newton_tol * f_ref
    control = _StepControl(p, sysm.fid, v, w)
    book = _Bookkeeping(sysm, drive, p, fidelity, v, w)

    com = initial_state(sysm)
    if sysm.settle:
        com = _settle(sysm, com, control.dt_max, scale_of(sysm, r_s), tol)
        drive.start_from(com)
    f_com, _, out_com = drive.assemble(com, com, control.dt_max, tangent=False)
    if sysm.settle:
        book.start(com, out_com)
    t = 0.0
    prev_inc = None
    stabilised = None    # the time the dampers first came on (solver.stabilisation), if they did
    plain, episodes = None, 0   # while they are on: the system without them; how often they came on
    while t < p.t_max_s * (1 - 1e-12):
        if book.steps >= MAX_STEPS:
            raise _Fail(f"step limit {MAX_STEPS} reached at t = {t:.4g} s", stabilised)
        h = min(control.dt, p.t_max_s - t)
        trial = com.copy()
        du_s = drive.prescribe(trial, com, t + h, h)
        if prev_inc is not None:  # predictor: continue the last increment's velocity
            _apply(trial, prev_inc * (h / prev_inc_dt), free, drive)
        ok, its, f, out = _newton(drive, trial, com, h, free, scale, tol, 1e-4 * f_ref, lin)
        book.newton += its
        if not ok and prev_inc is not None:   # retry without the predictor
            trial = com.copy()
            drive.prescribe(trial, com, t + h, h)
            ok, its, f, out = _newton(drive, trial, com, h, free, scale, tol, 1e-4 * f_ref, lin)
            book.newton += its
        if not ok:
            book.rejected += 1
            prev_inc = None
            if control.at_floor(h):
                # no step size converges: an instability (see solver.stabilisation); go on with
                # dampers on every free node, from the last accepted state
                if plain is not None:
                    raise _Fail(f"Newton did not converge at t = {t:.6g} s (step {h:.3g} s), with the viscous "
                                f"stabilisation on since t = {stabilised:.6g} s", stabilised)
                if episodes >= STABILISATION_MAX_EPISODES:
                    raise _Fail(f"Newton's method does not converge at t = {t:.4g} s after the dampers came on "
                                f"{episodes} times (an instability the solver cannot pass)", stabilised)
                stabilised = t if stabilised is None else stabilised
                episodes += 1
                plain, damper_peak_N = (sysm, drive, lin), 0.0
                sysm, drive, lin, damper = _stabilise(sysm, drive, com, v, w, r_s, control.r_fruit,
                                                      damper_share * f_ref)
                book.sysm, book.drive = sysm, drive
                f_com, _, out_com = drive.assemble(com, com, h, tangent=False)   # (the dampers' output at rest)
                control.dt = control.dt_stabilised
                continue
            control.after_failed_newton(h, t)
            continue
        ddv = control.damage_increment(com, out["layer"])
        step_inc = _increment(com, trial)
        if control.too_far(h, ddv, com, trial, step_inc):
            book.rejected += 1
            continue
        t += h
        book.accept(com, f_com, out_com, trial, f, out, du_s, t)
        trial.history = {grp.name: grp.accepted(out[grp.name]) for grp in sysm.elements}
        prev_inc = drive.from_global(step_inc)[free]
        prev_inc_dt = h
        com, f_com, out_com = trial, f, out
        if plain is not None:
            damper_N = damper.peak_force_N(out[damper.name])
            damper_peak_N = max(damper_peak_N, damper_N)
            if damper_N <= min(0.1 * damper_peak_N, damper_share * f_ref):
                # the unstable mode has run off and settled (the dampers' force is down to a
                # tenth of its peak and to what the drive's own speed gives): back to the static
                # problem (a later failure at the floor brings the dampers back)
                sysm, drive, lin = plain
                plain = None
                book.sysm, book.drive = sysm, drive
                del com.history[damper.name]
                f_com, _, out_com = drive.assemble(com, com, h, tangent=False)
        if book.stalk_broken or _separated(p, sysm, out["layer"]):   # the pick ends either way
            return _checked(book.result("ok", t, com, out), stabilised, episodes)
        control.after_accepted(h, its, ddv)
    return _checked(book.result("no_separation", t, com, out_com), stabilised, episodes)


# The viscous stabilisation (solver.stabilisation), measured on the three retention apples that
# fold at default (0 deg with a twist, thin branches): force and time agree to 0.02% for dampers
# from 1e-5 to 3e-3 of the layer's strength force, and their work tends to the snap's energy
# release (0.7-15% of the external work) as they get weaker; at 1e-3 and 1e-2 one of them (at
# 10 deg) takes a different path (76 N, the ledger off by 500x the external work). Coarse and fine
# do not fold there, which _confirmed's mesh check catches (solver/README.md, "Instabilities").
STABILISATION_FORCE_SHARE = 1e-4   # the dampers' force at the fruit surface's speed / the layer's strength force
STABILISATION_AGREEMENT = 0.005    # force and time with dampers 10x weaker agree this well, or the run fails
STABILISATION_MAX_BALANCE = 0.01   # |energy balance error| / external work allowed in a stabilised run
STABILISATION_MAX_EPISODES = 20    # how often the dampers may come on in one run


def _stabilise(sysm, drive, com, v, w, r_s, r_fruit_mm, damper_force_N):
    """The system with a ViscousStabiliser on every node that has a free DOF (but the driven
    node), its drive, its linear solver and the dampers; ``com`` gets the dampers' history (they
    start there)."""
    has_free = np.zeros(sysm.n_nodes, bool)
    has_free[drive.free // 6] = True
    has_free[drive.node] = False
    v_ref = v + w * r_fruit_mm     # the fastest speed the drive gives the fruit (its surface), mm/s
    c = damper_force_N / v_ref    # the dampers give damper_force_N at the fruit surface's speed
    grp = ViscousStabiliser(np.flatnonzero(has_free), c, r_s, com.x, com.r)
    stab = sysm.with_elements(grp)
    new_drive = _Drive(stab, drive.d, drive.v, drive.w)
    new_drive.shift = drive.shift
    com.history[grp.name] = grp.initial_history()
    return stab, new_drive, _LinearSolver(stab, new_drive.free), grp


def _checked(result, stabilised, episodes):
    """The result of a run that needed the dampers, with when they first came on, how often, and
    their share of the external work in ``info`` (simulate then checks it with _confirmed)."""
    if stabilised is None:
        return result
    work = result.energies_Nmm.get("stabilisation", 0.0)
    share = work / result.energies_Nmm["external"] if result.energies_Nmm["external"] > 0 else math.inf
    result.info["stabilised_from_s"] = stabilised
    result.info["stabilisation_share"] = share
    result.info["stabilisation_episodes"] = episodes
    return result


NEIGHBOUR_FIDELITY = {"coarse": "default", "default": "fine", "fine": "default"}   # the stabilisation's mesh check
STABILISATION_ONSET = 0.25   # the neighbouring mesh must meet the instability this close (relative) in time


def _attempt(inputs, p, fidelity, damper_share=None) -> RunResult:
    """_run, with a failure as a RunResult (its info holding ``stabilised_from_s`` when known)."""
    try:
        return _run(inputs, p, fidelity, damper_share)
    except _Fail as exc:
        info = {"fidelity": fidelity}
        if exc.stabilised_from_s is not None:
            info["stabilised_from_s"] = exc.stabilised_from_s
        return RunResult("failed", reason=str(exc), info=info)


def _confirmed(result: RunResult, weaker: RunResult, neighbour_name: str, neighbour: RunResult) -> RunResult:
    """``result`` (a run the dampers got through) if

    - the instability is the structure's, not the mesh's: the run at the neighbouring fidelity
      (NEIGHBOUR_FIDELITY) needs the dampers too, from within STABILISATION_ONSET of the same time
      (on the demo's thin branches at 0 deg only ``default`` folds: coarse and fine pass the point
      and agree with each other at 8.0 and 8.2 N, where the stabilised default run gives 22.8 N);
    - the answer is the static path's, not the dampers': the same run with dampers ten times
      weaker ends the same way with the same force and time (within STABILISATION_AGREEMENT);
    - both keep the energy ledger balanced (STABILISATION_MAX_BALANCE);

    else a failure that says which check failed. (The share of the work the dampers take is
    reported, not bounded: as they weaken it tends to the energy the instability releases.)"""
    if result.status == "failed":
        return result
    t = result.info["stabilised_from_s"]
    t_nb = neighbour.info.get("stabilised_from_s")
    why = None
    if t_nb is None:
        if neighbour.status == "failed":
            ended = f"fails ({neighbour.reason})"
        elif neighbour.status == "ok":
            ended = f"gives {neighbour.force_N:.4g} N at {neighbour.time_s:.4g} s"
        else:
            ended = f"ends {neighbour.status}"
        why = (f"at fidelity {neighbour_name} the run passes that point without an instability and {ended}: "
               f"it is the {result.info['fidelity']} mesh's")
    elif abs(t_nb - t) > STABILISATION_ONSET * t:
        why = f"at fidelity {neighbour_name} the instability comes at t = {t_nb:.4g} s"
    elif weaker.status != result.status or weaker.outcome != result.outcome:
        why = f"with dampers 10x weaker the run ends {weaker.status}" + (f"/{weaker.outcome}" if weaker.outcome else "")
    else:
        for r in (result, weaker):
            ext = r.energies_Nmm["external"]
            if not abs(r.info["energy_balance_error_Nmm"]) <= STABILISATION_MAX_BALANCE * abs(ext):
                why = (f"the energy balance is off by {r.info['energy_balance_error_Nmm']:.3g} N mm "
                       f"of {ext:.3g} N mm external work")
                break
        if why is None and result.status == "ok":
            for name in ("force_N", "time_s"):
                a, b = getattr(result, name), getattr(weaker, name)
                if abs(a - b) > STABILISATION_AGREEMENT * abs(b):
                    why = f"{name} is {a:.4g} with the dampers and {b:.4g} with dampers 10x weaker"
                    break
    if why is None:
        result.info["stabilisation_onset_at_neighbour_s"] = t_nb
        if result.status == "ok":
            result.info["stabilisation_agreement"] = max(abs(result.force_N / weaker.force_N - 1),
                                                         abs(result.time_s / weaker.time_s - 1))
        return result
    return RunResult("failed", reason=f"Newton's method fails at t = {t:.4g} s (an instability) and the viscous "
                                      f"stabilisation's result is not confirmed: {why}",
                     info={"fidelity": result.info["fidelity"], "stabilised_from_s": t})


def scale_of(sysm, r_s):
    """Residual scale per DOF: forces as they are, moments divided by the stalk's radius."""
    return np.where(np.arange(sysm.ndof) % 6 < 3, 1.0, 1.0 / r_s)


def _settle(sysm, st, dt, scale, tol):
    """The static equilibrium under the effects' loads (e.g. the fruit's weight) with the fruit
    hanging free, before the gripper holds it (``System.settle``): Newton on every DOF but the
    supports' (dense: a few hundred DOFs), the loads ramped in equal increments (groups with a
    ``load_factor``; 1, 2, 4, ... 64 increments until every one converges: a fruit hanging off its
    stalk's axis swings, and the unloaded tangent has no pendulum stiffness), histories committed.
    Raises _Fail if it does not converge."""
    fixed = np.zeros(sysm.ndof, bool)
    for m in sysm.fixed_nodes:
        fixed[6 * m:6 * m + 6] = True
    free = np.flatnonzero(~fixed)
    loads = [grp for grp in sysm.elements if hasattr(grp, "load_factor")]
    try:
        for n_inc in (1, 2, 4, 8, 16, 32, 64):
            trial = st.copy()
            for i in range(1, n_inc + 1):
                for grp in loads:
                    grp.load_factor = i / n_inc
                if not _settle_newton(sysm, trial, st, dt, free, scale[free], tol):
                    break
            else:
                f, _, out = assemble(sysm, trial, st, dt, tangent=False)
                trial.history = {grp.name: grp.accepted(out[grp.name]) for grp in sysm.elements}
                return trial
    finally:
        for grp in loads:
            grp.load_factor = 1.0
    raise _Fail("the fruit's settling under its loads before the grip did not converge")


def _settle_newton(sysm, trial, com, dt, free, scale, tol):
    lin = _LinearSolver(sysm, free)   # (the compiled band LU: LAPACK's round-off depends on the machine)
    for _ in range(2 * MAX_NEWTON):
        f, k, out = assemble(sysm, trial, com, dt)
        norm = _norm(f, free, scale)
        if norm <= tol:
            return True
        if not math.isfinite(norm) or norm > 1e9:
            return False
        inc = np.zeros(sysm.ndof)   # (no drive yet: the increment is already in global components)
        if not lin.factor(k):
            return False
        inc[free] = lin.solve(-f[free])
        kernels.apply_increment(trial.x, trial.r, inc.reshape(-1, 6))
    return False


def _increment(a, b):
    """Generalised increment from state a to state b: translations and spatial rotation vectors."""
    out = np.empty((a.x.shape[0], 6))
    kernels.increment(a.x, a.r, b.x, b.r, out)
    return out.reshape(-1)


def _separated(p, sysm, out_layer):
    g, dv = out_layer.g, out_layer.dv
    if np.all(dv >= p.separation_damage):
        return True
    if dv.max() < p.separation_damage:
        return False
    g2 = np.sum(g * g, axis=1) * sysm.layer.w_mm2
    total = g2.sum()
    return bool(total > 0 and exact.dot(g2, 1 - dv) / total <= p.separation_stiffness_fraction)


def _specimen_displacement(sysm, st):
    """|travel of the stalk's lower end relative to the branch face centre| (mm).

    What a tensile test of a branch-layer-stalk specimen measures between its grips: the
    stalk's and the layer's deformation without the bending of the branch beside the joint.
    """
    lay = sysm.layer
    j, s = lay.node_branch, sysm.node_s
    face = st.x[j] + exact.matvec(st.r[j], lay.offset_mm)
    face0 = sysm.x0[j] + lay.offset_mm
    return exact.norm((st.x[s] - face) - (sysm.x0[s] - face0))
