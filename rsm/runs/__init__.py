"""Campaigns: dispatch every row of a design to the solver, keep each result safe in a store.

- ``keys``: the run key (sha256 of canonical JSON of inputs, parameters, fidelity, solver version).
- ``solvers``: resolve ``package.module:function`` solver specs, their parameter loaders and the
  input and output names they declare (``INPUT_NAMES``, ``OUTPUT_NAMES``, ``INPUT_TYPE``).
- ``host``: the solver host, a child process that runs solver calls so a hung or crashed run
  can be killed and replaced without taking the campaign down.
- ``task``: the one task function every executor runs.
- ``executors``: serial, local pool and Dask behind one ``concurrent.futures``-style interface.
- ``store``: the SQLite result store (WAL, one transaction per finished run, claims).
- ``design``: reading and checking a design CSV, writing the results CSV.
- ``campaign``: the loop that reuses, dispatches, retries and records.
"""
from .campaign import CampaignConfig, CampaignSummary, run_campaign  # noqa: F401
from .store import RunStore  # noqa: F401
