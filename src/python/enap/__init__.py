"""enap: learn automata and prove things about them, from Python.

Three things most users do:

* learn a model of a system you can reset and feed inputs -- any object with AALpy's
  ``pre()`` / ``step(input)`` / ``post()`` protocol -- with :func:`learn` (L#, L*, KV);
* learn a probabilistic Mealy machine (PMM) of a task from demonstrations given as NumPy arrays
  with :func:`learn_pmm` (the extended L* of the ENAP paper), and drive it step by step with a
  :class:`Controller`;
* check a model: ``model.check('P>=0.9 [ F "goal" ]')``, ``model.check_ltl(...)``,
  ``model.check_ltlf(...)``, ``model.check_spec(path)``.

Models are read and written in the formats of the ``enap`` command line (AALpy's DOT dialect,
enap JSON, PRISM) with :func:`load` and :meth:`Model.save`; datasets (``.jsonl``, ``.npz``) are
read into NumPy arrays by :func:`load_dataset`. Bad input raises :class:`EnapError`
with the command line's message.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Hashable, Optional, Sequence, Union

import numpy as _np

if TYPE_CHECKING:
    import numpy as np
    from numpy.typing import ArrayLike

from ._native import (
    CheckResult,
    Controller,
    EnapError,
    Model,
    NondeterminismError,
    Policy,
    Symbolizer,
    __version__,
    learn,
    load,
    load_dataset,
)
from ._native import learn_pmm as _learn_pmm
from ._native import symbolize as _symbolize

__all__ = [
    "CheckResult",
    "Controller",
    "EnapError",
    "Model",
    "NondeterminismError",
    "Policy",
    "Symbolizer",
    "__version__",
    "learn",
    "learn_pmm",
    "load",
    "load_dataset",
    "symbolize",
]


def _floats(name, array, ndim=2):
    """A C-contiguous float64 view of ``array`` (copied only when its layout or dtype differ)."""
    a = _np.ascontiguousarray(array, dtype=_np.float64)
    if a.ndim == 1 and ndim == 2:
        a = a.reshape(-1, 1)
    if a.ndim != ndim:
        raise EnapError(f"{name} must be a {ndim}-D array (one row per step), not {a.ndim}-D")
    return a


def _episode_starts(rows, episode_starts, episode_index):
    if episode_starts is not None and episode_index is not None:
        raise EnapError("give episode_starts or episode_index, not both")
    if episode_starts is not None:
        return _np.ascontiguousarray(episode_starts, dtype=_np.int64).reshape(-1)
    if episode_index is None:
        raise EnapError(
            "say where episodes begin: episode_starts (first row of each episode) or "
            "episode_index (LeRobot's per-step episode number)"
        )
    index = _np.asarray(episode_index).reshape(-1)
    if len(index) != rows:
        raise EnapError(f"episode_index has {len(index)} entries for {rows} steps")
    if rows == 0:
        return _np.zeros(0, dtype=_np.int64)
    change = _np.empty(rows, dtype=bool)
    change[0] = True
    change[1:] = index[1:] != index[:-1]
    starts = _np.flatnonzero(change)
    if len(_np.unique(index[starts])) != len(starts):
        raise EnapError("episode_index must keep each episode's steps together (one contiguous run per episode)")
    return starts.astype(_np.int64)


def _symbols(rows, inputs, input_names):
    """Input symbol ids and their names: integer arrays are ids, anything else is interned."""
    if inputs is None:
        return None, input_names
    arr = _np.asarray(inputs)
    if arr.dtype.kind in "iu" and arr.ndim == 1:
        return _np.ascontiguousarray(arr, dtype=_np.int64), (
            [str(n) for n in input_names] if input_names is not None else None
        )
    if input_names is not None:
        raise EnapError("input_names goes with integer symbol ids; give the symbols themselves or ids + names")
    index = {}
    ids = _np.empty(rows if rows else len(inputs), dtype=_np.int64)
    for row, symbol in enumerate(inputs):
        ids[row] = index.setdefault(symbol, len(index))
    names = [str(s) for s in index]
    if len(set(names)) != len(names):
        names = [repr(s) for s in index]
    return ids, names


def learn_pmm(
    actions: "ArrayLike",
    inputs: "Optional[Union[ArrayLike, Sequence[Hashable]]]" = None,
    features: "Optional[ArrayLike]" = None,
    embeddings: "Optional[ArrayLike]" = None,
    episode_starts: "Optional[ArrayLike]" = None,
    episode_index: "Optional[ArrayLike]" = None,
    input_names: "Optional[Sequence[Any]]" = None,
    episode_ids: "Optional[Sequence[Any]]" = None,
    **options: Any,
) -> Model:
    """Learns a probabilistic Mealy machine from demonstrations (``enap learn pmm``).

    Every array has one row per step, flat over the episodes (LeRobot's layout):

    * ``actions``: ``(N, d)`` floats (a 1-D array is one action coordinate);
    * ``inputs``: the ``N`` input symbols -- integer ids (named by ``input_names``, else
      ``c0, c1, ...``) or any hashable values (strings, ints, tuples); or
    * ``features``: ``(N, f)`` floats to be turned into symbols by HDBSCAN first;
    * ``embeddings``: optional ``(N, e)`` history embeddings (the ``embeddings`` encoder);
    * ``episode_starts`` (first row of each episode) or ``episode_index`` (episode number per step).

    ``options`` are ``enap learn pmm``'s, spelled with ``_``: ``rules`` ("enap", "paper",
    "algorithm1"), ``tau_sim``, ``action_tol``, ``encoder`` ("window:1", "random-rnn",
    "embeddings", ...), ``seed``, ``max_rounds``, ``prune``, ``holdout``, ``symbolize``,
    ``min_cluster_size``, ``min_samples``, ``cluster_epsilon``, ``pca_dims``, ``noise``.
    Returns the PMM as a :class:`Model` whose ``stats`` say what learning did and whose
    ``symbolizer`` is the fitted one when features were symbolized.
    """
    actions = _floats("actions", actions)
    rows = actions.shape[0]
    starts = _episode_starts(rows, episode_starts, episode_index)
    ids, names = _symbols(rows, inputs, input_names)
    return _learn_pmm(
        actions,
        starts,
        inputs=ids,
        input_names=names,
        features=None if features is None else _floats("features", features),
        embeddings=None if embeddings is None else _floats("embeddings", embeddings),
        episode_ids=None if episode_ids is None else [str(e) for e in episode_ids],
        **options,
    )


def symbolize(features: "ArrayLike", **options: Any) -> "tuple[np.ndarray, Symbolizer]":
    """Turns continuous features (``(N, f)``, one row per step) into symbols with HDBSCAN.

    Returns ``(symbols, symbolizer)``: an ``int64`` array with the symbol id of every row
    (indexing ``symbolizer.symbols``) and the fitted :class:`Symbolizer` for new steps. The
    options are ``min_cluster_size``, ``min_samples``, ``cluster_epsilon``, ``pca_dims`` and
    ``noise`` ("own" or "nearest"), as for ``enap symbolize``.
    """
    return _symbolize(_floats("features", features), **options)
