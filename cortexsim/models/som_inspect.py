"""Inspecting a trained SOM: what MiniSom and somoclu users look at.

A mixin of :class:`cortexsim.SOM` (it uses the model's winner search
``_bmu_chunks``, ``weights_``, ``shape``, ``lattice``, ``torus``, ``metric``):

* ``distance_map`` - the U-matrix (Ultsch & Siemon 1990): for each unit the
  mean (or max, or sum) input-space distance d(w_j, w_k) to its lattice
  neighbours k (8 on the rectangular lattice, 6 on the hexagonal), divided by
  its largest value.
* ``activation_response``, ``win_map``, ``labels_map`` - hit counts, the
  samples and the label counts each unit wins.
* ``quantization`` - each sample's winner prototype w_s; ``quantization_error``
  = mean d(v, w_s) and ``topographic_error`` = the fraction of samples whose
  two best units are not lattice neighbours (Kiviluoto 1996), both streamed
  over chunks of ``QUERY_CHUNK`` rows: memory stays bounded however many
  samples there are (a ``numpy.memmap`` works as ``X``).
* ``cluster_units`` / ``predict_clusters`` - the codebook clustered (Ward
  linkage, connected on the lattice: Vesanto & Alhoniemi 2000), and the
  cluster of each sample's winner.

Every query of samples takes NaN as missing when the model's ``missing`` is
``"ignore"`` (the winner on the present components: :mod:`cortexsim.kernels.som_missing`).
"""

from __future__ import annotations

from collections import Counter, defaultdict
from typing import Iterator

import numpy as np

from ..errors import ConfigError
from ..validation import check_choice, check_int
from .lattice import are_adjacent, neighbour_table

QUERY_CHUNK = 65_536  # rows per winner search in the streamed queries
SCALINGS = ("mean", "max", "sum")


def codebook_distance(a: np.ndarray, b: np.ndarray, metric: str, periods: tuple[float, ...]) -> np.ndarray:
    """d(a, b) row-wise in input space (periodic dims the short way), as the winner search measures it."""
    a = np.asarray(a, np.float64)
    b = np.asarray(b, np.float64)
    if metric == "cosine":
        na = np.linalg.norm(a, axis=-1)
        nb = np.linalg.norm(b, axis=-1)
        return 1.0 - (a * b).sum(-1) / np.maximum(na * nb, 1e-30)
    diff = a - b
    per = np.asarray(periods, np.float64)
    if per.size and (per > 0).any():
        p = np.where(per > 0, per, 1.0)
        diff = np.where(per > 0, diff - p * np.round(diff / p), diff)
    if metric == "manhattan":
        return np.abs(diff).sum(-1)
    return np.sqrt((diff * diff).sum(-1))


class SOMInspection:
    """Mixin: the inspection methods of :class:`cortexsim.SOM` (module docstring)."""

    def _bmu_chunks(self, X) -> Iterator[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        raise NotImplementedError

    def _check_rows(self, X, n_features=None) -> np.ndarray:
        raise NotImplementedError

    def _coords(self, idx: np.ndarray) -> list[tuple[int, int]]:
        r, c = np.divmod(np.asarray(idx, np.int64), self.shape[1])
        return list(zip(r.tolist(), c.tolist()))

    def distance_map(self, scaling: str = "mean") -> np.ndarray:
        """The U-matrix: (H, W), each unit's ``scaling`` ("mean", "max" or "sum") of
        d(w_j, w_k) over its lattice neighbours k, divided by the largest (max 1)."""
        check_choice(scaling, "scaling", SCALINGS)
        m = self._matched_dims()  # output dimensions (n_match) take no part, as in the winner search
        w = self.weights_.reshape(self.n_units, -1)[:, :m]
        table = neighbour_table(self.shape, self.lattice, self.torus)
        valid = table >= 0
        d = codebook_distance(w[:, None, :], w[np.where(valid, table, 0)], self.metric, self._periods[:m])
        d = np.where(valid, d, np.nan)
        with np.errstate(invalid="ignore"):  # a 1 x 1 sheet has no neighbours
            um = {"mean": np.nanmean, "max": np.nanmax, "sum": np.nansum}[scaling](d, axis=1) \
                if valid.any() else np.zeros(self.n_units)
        um = np.nan_to_num(um)
        top = um.max()
        return (um / top if top > 0 else um).reshape(self.shape)

    def activation_response(self, X) -> np.ndarray:
        """(H, W) counts: how many samples of X each unit wins."""
        counts = np.zeros(self.n_units, np.int64)
        for first, _, _ in self._bmu_chunks(X):
            counts += np.bincount(first, minlength=self.n_units)
        return counts.reshape(self.shape)

    def win_map(self, X, return_indices: bool = False) -> dict[tuple[int, int], list]:
        """{(row, col): the samples of X (or their indices) that unit wins}, units that win none left out."""
        x = self._check_rows(X, n_features=sorted({self._matched_dims(), self.n_features_in_}))
        out: dict[tuple[int, int], list] = defaultdict(list)
        for i, key in enumerate(self._coords(self.predict(x))):
            out[key].append(i if return_indices else x[i])
        return out

    def labels_map(self, X, labels) -> dict[tuple[int, int], Counter]:
        """{(row, col): Counter of the labels of the samples that unit wins}."""
        lab = np.asarray(labels)
        idx = self.predict(X)
        if lab.shape[0] != idx.shape[0]:
            raise ConfigError("labels", f"must have one label per sample ({idx.shape[0]}), got {lab.shape[0]}")
        out: dict[tuple[int, int], Counter] = defaultdict(Counter)
        for key, label in zip(self._coords(idx), lab.tolist()):
            out[key][label] += 1
        return out

    def quantization(self, X) -> np.ndarray:
        """(n, D) the winning prototype w_s of each sample (all D dimensions)."""
        w = self.weights_.reshape(self.n_units, -1)
        return w[self.predict(X)]

    def quantization_error(self, X) -> float:
        """Mean distance d(v, w_s) between each sample and its winner (streamed in chunks)."""
        parts = [(float(np.mean(dist)), dist.shape[0]) for _, _, dist in self._bmu_chunks(X)]
        if len(parts) == 1:  # exactly np.mean, as before streaming
            return parts[0][0]
        return sum(m * n for m, n in parts) / sum(n for _, n in parts)

    def topographic_error(self, X) -> float:
        """Fraction of samples whose first and second winners are not lattice neighbours
        (8-neighbourhood rectangular, 6 hexagonal; wrapping on a torus) (Kiviluoto 1996)."""
        bad, n = 0, 0
        for first, second, _ in self._bmu_chunks(X):
            bad += int(np.count_nonzero(~are_adjacent(self.shape, self.lattice, self.torus, first, second)))
            n += first.shape[0]
        return bad / n

    def cluster_units(self, n_clusters: int = 8) -> np.ndarray:
        """(H, W) cluster label of each unit: Ward clustering of the codebook, each cluster
        connected on the lattice (Vesanto & Alhoniemi 2000)."""
        from scipy.sparse import csr_matrix
        from sklearn.cluster import AgglomerativeClustering

        n = check_int(n_clusters, "n_clusters", 1, self.n_units)
        table = neighbour_table(self.shape, self.lattice, self.torus)
        rows, cols = np.nonzero(table >= 0)
        graph = csr_matrix((np.ones(rows.size), (rows, table[rows, cols])), shape=(self.n_units,) * 2)
        w = self.weights_.reshape(self.n_units, -1).astype(np.float64)
        model = AgglomerativeClustering(n_clusters=n, linkage="ward", connectivity=graph)
        return model.fit_predict(w).reshape(self.shape)

    def predict_clusters(self, X, n_clusters: int = 8) -> np.ndarray:
        """Cluster label (of :meth:`cluster_units`) of each sample's winner."""
        return self.cluster_units(n_clusters).ravel()[self.predict(X)]
