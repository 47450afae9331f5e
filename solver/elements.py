"""Element groups: the one interface ``structure.assemble`` loops over.

An element group owns a set of elements of one kind and knows

- ``name``: its key in ``State.history``, in the assembly's output and in the energy ledger;
- ``dofs``: (n_el, m) global DOFs of its elements (the linear solver's sparsity pattern);
- ``initial_history()``: its history variables at t = 0 (name -> array; may be empty);
- ``evaluate(x, r, history, dt_s, tangent, f, k)``: adds its internal forces into ``f`` (ndof,)
  and, when ``tangent``, their derivative into ``k`` (ndof, ndof), from node positions ``x``
  (n, 3) mm and rotations ``r`` (n, 3, 3), and its committed ``history``; returns its trial
  output, a named tuple;
- ``accepted(out)``: the history to commit from an accepted trial output;
- ``stored_energy(out)``: elastic energy held at that output (N mm), the ledger's "elastic";
- ``dissipation(out_old, out_new, history_old)``: what it dissipated over an accepted step,
  as ledger entries (name -> N mm, e.g. "plastic", "dissipated", "viscous"; a new effect may use
  a new name, which then appears in ``RunResult.energies_Nmm`` and in the balance).

Beams and the cohesive layer run compiled kernels (solver.kernels); a group written in plain
numpy (as the test's example spring) works just as well.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from . import beam, cohesive, exact, kernels
from .layer import Layer


class ElementGroup:
    """Base class of element groups (see the module docstring for the contract)."""

    name: str = ""
    dofs: np.ndarray

    def initial_history(self) -> dict:
        return {}

    def evaluate(self, x, r, history, dt_s, tangent, f, k):  # pragma: no cover - interface
        raise NotImplementedError

    def accepted(self, out) -> dict:
        return {}

    def stored_energy(self, out) -> float:
        return 0.0

    def dissipation(self, out_old, out_new, history_old) -> dict:
        return {}


def flat(a):
    """a as a contiguous flat float array (a view when it already is one)."""
    return np.ascontiguousarray(a, dtype=float).reshape(-1)


def _edofs(pairs):
    base = 6 * np.asarray(pairs)
    return np.concatenate([base[:, :1] + np.arange(6), base[:, 1:] + np.arange(6)], 1)


class BeamOutput(NamedTuple):
    """Trial output of a beam group: strains (n_el, 3) and, for fibre sections, fibre stress
    (MPa), plastic strain and hardening variable (n_el, nf); None for elastic sections."""

    gamma: np.ndarray
    kappa: np.ndarray
    sigma: np.ndarray | None
    ep: np.ndarray | None
    alpha: np.ndarray | None


class BeamSet:
    """Beam groups packed for kernels.beam_set, in assembly order: ``arrays`` (see beam_set),
    ``n`` elements, ``n_fibre`` fibre values (flat: each fibre-section element's fibres in a
    row), and each group's element and flat fibre ranges (``ranges``: (e0, e1, h0, h1))."""

    def __init__(self, groups):
        gs = [grp.group for grp in groups]
        nf = [g.fibre_w_mm2.size if g.plastic else 0 for g in gs]
        self.n = sum(g.n for g in gs)
        per_el = np.concatenate([np.full(g.n, f, np.int64) for g, f in zip(gs, nf)])
        c = np.ascontiguousarray
        self.arrays = (
            c(np.concatenate([g.nodes for g in gs]), dtype=np.int64),
            c(np.concatenate([grp.dofs for grp in groups]), dtype=np.int64),
            c(np.concatenate([g.frame for g in gs]), dtype=float),
            c(np.concatenate([g.length_mm for g in gs]), dtype=float),
            c(np.concatenate([np.broadcast_to(g.c_gamma, (g.n, 3)) for g in gs]), dtype=float),
            c(np.concatenate([np.broadcast_to(g.c_kappa, (g.n, 3)) for g in gs]), dtype=float),
            np.concatenate([np.full(g.n, i, np.int64) for i, g in enumerate(gs)]),      # group of each element
            np.concatenate([[0], np.cumsum(per_el)[:-1]]).astype(np.int64),             # its fibres' offset
            np.array([1 if g.plastic else 0 for g in gs], np.int64),
            np.concatenate([[0], np.cumsum(nf)]).astype(np.int64),                     # fibre points per group
            c(np.concatenate([np.reshape(g.fibre_y_mm, (-1, 2)) if g.plastic else np.zeros((0, 2)) for g in gs]),
              dtype=float),
            c(np.concatenate([np.ravel(g.fibre_w_mm2) if g.plastic else np.zeros(0) for g in gs]), dtype=float),
            c(np.array([[g.modulus_MPa, g.hardening_MPa, g.yield_MPa, g.failure_MPa] for g in gs], float)))
        self.n_fibre = int(per_el.sum())
        e0 = np.concatenate([[0], np.cumsum([g.n for g in gs])]).astype(int)
        h0 = np.concatenate([[0], np.cumsum([g.n * f for g, f in zip(gs, nf)])]).astype(int)
        self.ranges = [(e0[i], e0[i + 1], h0[i], h0[i + 1]) for i in range(len(gs))]


class BeamElements(ElementGroup):
    """Co-rotational beams (solver.beam) of one section; fibre sections carry plasticity."""

    def __init__(self, name: str, group: beam.BeamGroup):
        self.name, self.group = name, group
        self.dofs = _edofs(group.nodes).astype(np.int64)
        self._n, self._plastic = group.n, bool(group.plastic)
        self._nf = group.fibre_w_mm2.size if group.plastic else 0
        self._set = BeamSet([self])       # (this group alone, for evaluate)
        self._none = np.zeros(0)

    def initial_history(self):
        if not self._plastic:
            return {}
        z = np.zeros((self._n, self._nf))
        return {"ep": z.copy(), "alpha": z.copy(), "sigma": z.copy()}

    def evaluate(self, x, r, history, dt_s, tangent, f, k):
        n = self._n
        strain = np.empty((n, 6))
        if self._plastic:
            fib = np.empty((3, n * self._nf))   # (one allocation: evaluate runs ~500 times a run)
            kernels.beam_set(x, r, self._set.arrays, 0, n, flat(history["ep"]), flat(history["alpha"]), tangent,
                             f, k, strain, fib[0], fib[1], fib[2])
        else:
            none = self._none
            kernels.beam_set(x, r, self._set.arrays, 0, n, none, none, tangent, f, k, strain, none, none, none)
            fib = None
        return self.output_of(strain, fib, copy=False)

    def output_of(self, strain, fibres, copy=True):
        """BeamOutput from strains (n, 6) and flat fibre stress, plastic strain and hardening
        (3, n nf) (copies unless ``copy`` is False)."""
        if copy:
            strain = strain.copy()
        if not self._plastic:
            return BeamOutput(strain[:, :3], strain[:, 3:], None, None, None)
        fib = fibres.reshape(3, self._n, self._nf)
        sig, ep, alpha = fib.copy() if copy else fib
        return BeamOutput(strain[:, :3], strain[:, 3:], sig, ep, alpha)

    def accepted(self, out):
        if not self.group.plastic:
            return {}
        return {"ep": out.ep, "alpha": out.alpha, "sigma": out.sigma}

    def stored_energy(self, out):
        fib = None if out.sigma is None else (out.sigma, out.ep, out.alpha)
        return float(beam.strain_energy(self.group, out.gamma, out.kappa, fib).sum())

    def dissipation(self, out_old, out_new, history_old):
        if not self.group.plastic:
            return {}
        g = self.group
        return {"plastic": kernels.plastic_work(np.ascontiguousarray(g.length_mm, dtype=float),
                                                np.ascontiguousarray(g.fibre_w_mm2, dtype=float), history_old["sigma"],
                                                out_new.sigma, history_old["ep"], out_new.ep)}


class LayerOutput(NamedTuple):
    """Trial output of the cohesive layer, per section point: openings g (np, 3) mm, tractions
    (np, 3) MPa, rate-independent and viscous damage (np,), and the equivalent, onset and
    failure openings delta, d0, df (np,) mm."""

    g: np.ndarray
    traction: np.ndarray
    d: np.ndarray
    dv: np.ndarray
    delta: np.ndarray
    d0: np.ndarray
    df: np.ndarray


class LayerElement(ElementGroup):
    """The cohesive disk between the branch and the stalk (solver.layer, solver.cohesive)."""

    def __init__(self, name: str, lay: Layer):
        self.name, self.layer = name, lay
        j, t = lay.node_branch, lay.node_stalk
        self.dofs = _edofs([[j, t]]).astype(np.int64)
        law = lay.law
        self._law = np.array([law.penalty_N_mm3, law.delta0_normal_mm, law.delta0_shear_mm, law.mode1_energy_N_mm,
                              law.mode2_energy_N_mm, 0.0 if law.mixed_mode_law == "power" else 1.0, law.exponent,
                              law.viscosity_s], float)
        self._frame = np.ascontiguousarray(lay.frame, dtype=float)
        self._offset = np.ascontiguousarray(lay.offset_mm, dtype=float)
        self._y = np.ascontiguousarray(lay.y_mm, dtype=float)
        self._w = np.ascontiguousarray(lay.w_mm2, dtype=float)

        self._pts = np.empty((self._w.size, 11))     # the output kernels.newton writes (Fused)

    def initial_history(self):
        return {"d": np.zeros(self._w.size), "dv": np.zeros(self._w.size)}

    def kernel_args(self, history):
        """kernels.layer's arguments but the configuration, the time step and the global arrays
        (for kernels.assemble_system): the committed ``history`` and the output buffer."""
        lay = self.layer
        return (int(lay.node_branch), int(lay.node_stalk), self.dofs[0], self._frame, self._offset, self._y, self._w,
                self._law,
                np.ascontiguousarray(history["d"]), np.ascontiguousarray(history["dv"]), self._pts)

    def buffered_output(self):
        """The output the last kernels.assemble_system wrote (a copy)."""
        return self._output(self._pts.copy())

    @staticmethod
    def _output(pts):
        return LayerOutput(pts[:, 0:3], pts[:, 3:6], pts[:, 6], pts[:, 7], pts[:, 8], pts[:, 9], pts[:, 10])

    def evaluate(self, x, r, history, dt_s, tangent, f, k):
        a = self.kernel_args(history)
        pts = np.empty((self._w.size, 11))
        kernels.layer(x, r, *a[:10], float(dt_s), tangent, f, k, pts)   # (the compiled types of kernels.newton's)
        return self._output(pts)

    def accepted(self, out):
        return {"d": out.d, "dv": out.dv}

    def stored_energy(self, out):
        return exact.dot(self.layer.w_mm2, cohesive.free_energy(self.layer.law, out.g, out.dv))

    def dissipation(self, out_old, out_new, history_old):
        # the work of the tractions minus the change of the stored energy is what the layer
        # dissipated; the fracture part is the increment of F(d) (cohesive.fracture_potential),
        # the rest is viscous (kernels.layer_dissipation: these sums, compiled)
        total, fracture = kernels.layer_dissipation(
            self.layer.law.penalty_N_mm3, self._w, out_old.g, out_old.traction, out_new.g, out_new.traction,
            history_old["dv"], out_new.dv, out_new.d0, out_new.df)
        return {"dissipated": fracture, "viscous": total - fracture}


class CompiledExtra(ElementGroup):
    """An element group other than beams and the layer that has a compiled kernel
    (``kernels.extra``): a dead load or a slip joint. It gives its row of the kernel's ``ex``
    arrays and reads its output back from the row the kernel wrote, so the Python loop
    (``evaluate``, which calls the same kernel) and the compiled Newton solve give the same numbers.

    What makes a group one is its ``extra_kind`` attribute (``is_compiled_extra``), so an effect
    module may define its group without importing this module at its top (solver.effects' rule);
    ``evaluate_extra`` is the evaluate such a group calls."""

    extra_kind: int                    # kernels.EXTRA_*

    def extra_row(self, history):
        """(dofs (12,) int, par (8,) float, hist float) for the committed ``history``."""
        raise NotImplementedError  # pragma: no cover - interface

    def output_of_extra(self, row):
        """The group's output (a named tuple) from its kernel output row (8,) (copied)."""
        raise NotImplementedError  # pragma: no cover - interface

    def evaluate(self, x, r, history, dt_s, tangent, f, k):
        return evaluate_extra(self, x, r, history, tangent, f, k)


def is_compiled_extra(group) -> bool:
    return getattr(group, "extra_kind", None) is not None


def evaluate_extra(group, x, r, history, tangent, f, k):
    """ElementGroup.evaluate of a compiled extra: its kernel (kernels.extra) on its row."""
    dofs, par, hist = group.extra_row(history)
    row = np.empty(8)
    kernels.extra(int(group.extra_kind), x, r, np.ascontiguousarray(dofs, dtype=np.int64),
                  np.ascontiguousarray(par, dtype=float), float(hist), tangent, f, k, row)
    return group.output_of_extra(row)


class Fused:
    """A system's element groups packed for the compiled Newton solve (kernels.newton): the beam
    groups as one BeamSet, the cohesive layer and the compiled extras (CompiledExtra), assembled
    in the system's order (``seg``: runs of one kind). ``fuse`` gives None for a system with any
    other group (e.g. a numpy group an effect adds), which then runs the Python loop over
    ``ElementGroup.evaluate``; both give the same numbers (tested)."""

    def __init__(self, groups):
        self.groups = tuple(groups)
        self.beams = tuple(g for g in self.groups if isinstance(g, BeamElements))
        self.layer = next(g for g in self.groups if isinstance(g, LayerElement))
        self.extras = tuple(g for g in self.groups if is_compiled_extra(g))
        self.set = BeamSet(self.beams)
        seg, n_beam, n_extra = [], 0, 0
        for g in self.groups:          # runs of one kind, in the system's order
            if isinstance(g, BeamElements):
                kind, lo, hi = 0, n_beam, n_beam + g._n
                n_beam = hi
            elif isinstance(g, LayerElement):
                kind, lo, hi = 1, 0, 0
            else:
                kind, lo, hi = 2, n_extra, n_extra + 1
                n_extra = hi
            if seg and kind != 1 and seg[-1][0] == kind:
                seg[-1][2] = hi
            else:
                seg.append([kind, lo, hi])
        self.seg = np.array(seg, np.int64)
        self.strain = np.empty((self.set.n, 6))        # the outputs kernels.newton writes
        self.fibres = np.empty((3, self.set.n_fibre))
        self._plastic = [g for g in self.beams if g._plastic]
        self._none = np.zeros(0)
        ne = len(self.extras)
        self._ex_kind = np.array([g.extra_kind for g in self.extras], np.int64)
        self._ex_dofs = np.zeros((ne, 12), np.int64)
        self._ex_par = np.zeros((ne, 8))
        self._ex_hist = np.zeros(ne)
        self._ex_out = np.zeros((ne, 8))

    def args(self, history):
        """(beam set arrays, layer tuple, extras tuple, flat committed ep, alpha) for ``history``
        (State.history)."""
        if self._plastic:
            ep = np.concatenate([flat(history[g.name]["ep"]) for g in self._plastic])
            alpha = np.concatenate([flat(history[g.name]["alpha"]) for g in self._plastic])
        else:
            ep = alpha = self._none
        for e, g in enumerate(self.extras):
            self._ex_dofs[e], self._ex_par[e], self._ex_hist[e] = g.extra_row(history[g.name])
        ex = (self._ex_kind, self._ex_dofs, self._ex_par, self._ex_hist, self._ex_out)
        return self.set.arrays, self.layer.kernel_args(history[self.layer.name]), ex, ep, alpha

    def buffers(self):
        """The output buffers kernels.assemble_system and newton write: strain, sig, ep, alpha."""
        return self.strain, self.fibres[0], self.fibres[1], self.fibres[2]

    def outputs(self):
        """Each group's output of the last compiled assembly (name -> named tuple, copies)."""
        ranges = dict(zip((g.name for g in self.beams), self.set.ranges))
        strain, fibres = self.strain.copy(), self.fibres.copy()   # (one copy each; the groups get views)
        extras = {g.name: e for e, g in enumerate(self.extras)}
        out = {}
        for g in self.groups:
            if g is self.layer:
                out[g.name] = g.buffered_output()
            elif g.name in extras:
                out[g.name] = g.output_of_extra(self._ex_out[extras[g.name]].copy())
            else:
                e0, e1, h0, h1 = ranges[g.name]
                out[g.name] = g.output_of(strain[e0:e1], fibres[:, h0:h1], copy=False)
        return out


def fuse(groups):
    """Fused(groups), or None unless every group is a BeamElements, a CompiledExtra or the one
    LayerElement."""
    kinds = [type(g) for g in groups]
    if kinds.count(LayerElement) != 1 or not all(isinstance(g, (BeamElements, LayerElement)) or is_compiled_extra(g)
                                                 for g in groups):
        return None
    return Fused(groups)
