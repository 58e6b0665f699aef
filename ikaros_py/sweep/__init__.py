"""Sweeps: one graph run under several sets of overrides and seeds, one tidy results table.

A sweep spec (YAML, e.g. ``experiments/fig7.yaml``) is data, loaded and checked like a graph::

    description: Fig. 7 - width of the visual field
    graph: ../graphs/multi_agent.yaml     # relative to the spec file
    ticks: 4000                           # optional: else the graph's
    seeds: 10                             # a count (seeds 0..9) or a list [0, 3, 7]; default [seed] (0)
    signals: ["*.prediction"]             # optional: else the graph's record list
    set: {guards.speed: 0.1}              # overrides shared by every variant
    variants:                             # name -> overrides ...
      narrow: {scout1.visual_filter.fov: 30}
    grid:                                 # ... and/or the cartesian product of value lists
      scout1.visual_filter.fov: [60, 360]
    results: multi_agent                  # optional: which results function makes the table's rows
    figure: fig7                          # what `ikaros-py plot` draws from the sweep
    save_state: true                      # optional: each run keeps its final state in its recording
    load_state:                           # optional: each run starts from a state ...
      file: ../runs/train/a/seed{index}   # ... a .npz or a recording (newest state-*.npz, else checkpoint)
      only: ["*.attentive_tracker"]       # optional: only these instances (Runtime.load_state only=)

Runs are variants × seeds.  ``run_sweep`` records run ``(variant, k)`` into
``OUT/<variant>/seed<k>/`` (unless ``record=False``), keeps the sweep index
``OUT/sweep.json`` (the spec, its fingerprint, every run's status) current, and writes
``OUT/results.csv`` as runs finish: the rows of every complete run, in the spec's order
(variant, then seed), so the file is the same whatever the number of workers or the
pool.  The rows are made in the worker by a *results function* and come back through
the pool, so the table needs no shared file system.

Learned state (``states.py``): ``save_state: true`` makes each run write its state after its last
tick into its recording as ``state-TICK.npz`` (a recorder file: a re-run removes it; refused
under ``--no-recordings``).  ``load_state`` makes each run start from a state: ``file`` may
hold ``{seed}`` (the run's seed), ``{index}`` (the seed's position in ``seeds``, 0-based) and
``{variant}``; relative to the spec's directory; a state file, or a recording directory (its
newest ``state-*.npz``, else its newest checkpoint).  Every run's file must exist before the
first run starts (else exit 2 at the ``load_state`` line); a file that fails to load fails
that run only.  The fingerprint holds both keys and the state files' content hashes, so a
``--resume`` with other states is refused.  Both are data: checked, never executed.

Results functions belong to the paper layer, not the kernel: an installed package
registers ``NAME = "pkg.module:function"`` in the entry-point group ``ikaros_py.results``;
``function(recording)`` returns a list of row dicts, or None when the recording does not
hold what it needs.  The spec's ``results:`` picks one; without it, the first (by name)
that returns rows is used.  The kernel adds the columns ``run, variant, seed`` and one
``NAME.PARAM`` column per overridden parameter in front.

Pools (``--executor local|dask``): ``local`` (default) runs each run in its own forked worker
process, at most ``workers`` at once, so a killed worker is that run's failure and stopping
the sweep stops exactly the running runs; ``dask`` submits the runs to a Dask cluster
(``address``, else a ``distributed.LocalCluster`` of ``workers`` processes).

One file per concept: ``spec.py`` (the spec and its checks, the runs), ``results.py`` (results
functions), ``worker.py`` (``run_one``: one run in a worker), ``pools.py`` (the run pools),
``table.py`` (``results.csv``), ``runner.py`` (``run_sweep``), ``readback.py`` (``load_sweep``,
``load_results``), ``states.py`` (``save_state``, ``load_state``).  Every name is importable from ``ikaros_py.sweep``.
"""
# ruff: noqa: F401  -- re-exports: every name the one-file sweep.py had stays importable from here
from ..errors import GraphError
from .pools import (POOLS, PR_SET_PDEATHSIG, _SELF_STOP_WAIT, _STOP_WAIT, DaskPool, LocalPool, _child,
                    _die_with_parent, check_pool, make_pool)
from .readback import (TEXT_COLUMNS, Sweep, _number, _read_index, _results_file, is_sweep, load_results,
                       load_sweep, read_results)
from .results import RESULTS_GROUP, _import, results_catalog, results_rows
from .runner import (_WriteFailed, _bar, _done_before, _job, _main_thread, _raise_sigterm, _rebuild_rows,
                     _remove_variant, _resumable, _run_locked, _wait_unlocked, _what_changed, _write_index,
                     _write_tables, run_sweep)
from .spec import (_RESERVED, MAX_VARIANT_NAME, RESULTS_FILE, SCRATCH_DIR, SPEC_KEYS, SWEEP_FILE, Run,
                   _label, _line_of_error, _load_spec, _overrides, _seeds, _set_spec_keys,
                   _short, check_variant_name, check_variants, fingerprint, load_spec,
                   override_where, runs_of)
from .states import (PLACEHOLDERS, STATE_PREFIX, check_state_keys, located, newest_state, state_files, state_hashes,
                     state_key_lines)
from .table import ID_COLUMNS, ResultsTable, _cell
from .worker import _resume_from_checkpoint, _scratch_dir, clean_scratch, run_one
