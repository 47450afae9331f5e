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

from . import beam, cohesive, kernels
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


class BeamElements(ElementGroup):
    """Co-rotational beams (solver.beam) of one section; fibre sections carry plasticity."""

    def __init__(self, name: str, group: beam.BeamGroup):
        self.name, self.group = name, group
        g = group
        self.dofs = _edofs(g.nodes).astype(np.int64)
        self._nodes = np.ascontiguousarray(g.nodes, dtype=np.int64)
        self._frame = np.ascontiguousarray(g.frame, dtype=float)
        self._length = np.ascontiguousarray(g.length_mm, dtype=float)
        self._cg = np.array(np.broadcast_to(g.c_gamma, (g.n, 3)), dtype=float, order="C")   # (writable copies: one
        self._ck = np.array(np.broadcast_to(g.c_kappa, (g.n, 3)), dtype=float, order="C")   # compiled type for all groups)
        if g.plastic:
            self._fy = np.ascontiguousarray(g.fibre_y_mm, dtype=float)
            self._fw = np.ascontiguousarray(g.fibre_w_mm2, dtype=float)
        else:
            self._fy, self._fw = np.zeros((0, 2)), np.zeros(0)
        self._mat = np.array([g.modulus_MPa, g.hardening_MPa, g.yield_MPa, g.failure_MPa], float)
        # kernels.beam_group's constant arguments, and the (n, 0) fibre arrays of an elastic section
        self._static = (self._nodes, self.dofs, self._frame, self._length, self._cg, self._ck, bool(g.plastic),
                        self._fy, self._fw, self._mat)
        self._none = np.empty((g.n, 0))
        self._n, self._plastic = g.n, bool(g.plastic)
        # the outputs kernels.newton writes (Fused)
        self._strain = np.empty((g.n, 6))
        self._fib = np.empty((3, g.n, self._fw.size)) if g.plastic else None

    def initial_history(self):
        if not self.group.plastic:
            return {}
        z = np.zeros((self.group.n, self._fw.size))
        return {"ep": z.copy(), "alpha": z.copy(), "sigma": z.copy()}

    def evaluate(self, x, r, history, dt_s, tangent, f, k):
        n, nf = self._n, self._fw.size
        strain = np.empty((n, 6))
        if self._plastic:
            sig, ep, alpha = np.empty((3, n, nf))   # (one allocation: evaluate runs ~500 times a run)
            kernels.beam_group(x, r, *self._static, history["ep"], history["alpha"], tangent, f, k,
                               strain, sig, ep, alpha)
            return BeamOutput(strain[:, :3], strain[:, 3:], sig, ep, alpha)
        none = self._none
        kernels.beam_group(x, r, *self._static, none, none, tangent, f, k, strain, none, none, none)
        return BeamOutput(strain[:, :3], strain[:, 3:], None, None, None)

    def kernel_args(self, history):
        """kernels.beam_group's arguments but the configuration and the global arrays, as one
        tuple (for kernels.assemble_system): the committed ``history`` and the output buffers."""
        if self._plastic:
            ep, alpha = np.ascontiguousarray(history["ep"]), np.ascontiguousarray(history["alpha"])
            return self._static + (ep, alpha, self._strain, self._fib[0], self._fib[1], self._fib[2])
        none = self._none
        return self._static + (none, none, self._strain, none, none, none)

    def buffered_output(self):
        """The output the last kernels.assemble_system wrote (a copy)."""
        strain = self._strain.copy()
        if self._plastic:
            sig, ep, alpha = self._fib.copy()
            return BeamOutput(strain[:, :3], strain[:, 3:], sig, ep, alpha)
        return BeamOutput(strain[:, :3], strain[:, 3:], None, None, None)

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
        work = g.length_mm[:, None] * g.fibre_w_mm2 * 0.5 * (history_old["sigma"] + out_new.sigma) \
            * (out_new.ep - history_old["ep"])
        return {"plastic": float(np.sum(work))}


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
        return (int(lay.node_branch), int(lay.node_stalk), self.dofs[0], self._frame, self._offset, self._y, self._w, self._law,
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
        return float(self.layer.w_mm2 @ cohesive.free_energy(self.layer.law, out.g, out.dv))

    def dissipation(self, out_old, out_new, history_old):
        # the work of the tractions minus the change of the stored energy is what the layer
        # dissipated; the fracture part is the increment of F(d) (cohesive.fracture_potential),
        # the rest is viscous (kernels.layer_dissipation: these sums, compiled)
        total, fracture = kernels.layer_dissipation(
            self.layer.law.penalty_N_mm3, self._w, out_old.g, out_old.traction, out_new.g, out_new.traction,
            history_old["dv"], out_new.dv, out_new.d0, out_new.df)
        return {"dissipated": fracture, "viscous": total - fracture}


class Fused:
    """A system's element groups packed for the compiled Newton solve (kernels.newton): beam
    groups and one cohesive layer, assembled in the system's order. ``fuse`` gives None for a
    system with any other group (e.g. a numpy group an effect adds), which then runs the
    Python loop over ``ElementGroup.evaluate``; both give the same numbers (tested)."""

    SLOTS = 8   # beam groups per system: always this many tuples (empty ones pad), so that one
                # compiled kernels.newton serves every system (a tuple's length is part of its type)

    def __init__(self, groups):
        self.groups = tuple(groups)
        self.beams = tuple(g for g in self.groups if isinstance(g, BeamElements))
        self.layer = next(g for g in self.groups if isinstance(g, LayerElement))
        self.n_before = self.groups.index(self.layer)
        self._pad = (_EMPTY_BEAMS,) * (self.SLOTS - len(self.beams))

    def args(self, history):
        """(beam tuples, layer tuple) for the committed ``history`` (State.history)."""
        beams = tuple(g.kernel_args(history[g.name]) for g in self.beams) + self._pad
        return beams, self.layer.kernel_args(history[self.layer.name])

    def outputs(self):
        """Each group's output of the last compiled assembly (name -> named tuple, copies)."""
        return {g.name: g.buffered_output() for g in self.groups}


_i2, _f1, _f2 = np.zeros((0, 2), np.int64), np.zeros(0), np.zeros((0, 0))
_EMPTY_BEAMS = (_i2, np.zeros((0, 12), np.int64), np.zeros((0, 3, 3)), _f1, np.zeros((0, 3)), np.zeros((0, 3)), False,
                np.zeros((0, 2)), _f1, np.zeros(4), _f2, _f2, np.zeros((0, 6)), _f2, _f2, _f2)


def fuse(groups):
    """Fused(groups), or None unless every group is a BeamElements or the one LayerElement
    (and there are at most Fused.SLOTS beam groups)."""
    kinds = [type(g) for g in groups]
    if kinds.count(LayerElement) != 1 or any(k not in (BeamElements, LayerElement) for k in kinds) \
            or kinds.count(BeamElements) > Fused.SLOTS:
        return None
    return Fused(groups)
