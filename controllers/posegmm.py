"""Stable-pose layer of seed 001: a Gaussian mixture over grasp features (eq. 9) and its GMR."""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

# Feature names the hierarchical controller knows how to measure (controllers.hierarchical
# .pose_features). Controllable R = {Theta_np, alpha_o}, object Q = {L} (seed 001 sec. II-D).
DRIVE_FEATURES = ("drive_index", "drive_middle", "drive_thumb_fe", "drive_thumb_aa")
TRI_CONTROLLABLE = (*DRIVE_FEATURES, "alpha_o")
# The index-middle edge is left out of Q: on this hand the two pads sit side by side, 18 mm
# apart across the palm whatever the object, so that edge encodes the hand, not the object,
# and its near-zero spread over the demonstrations only makes the GMR extrapolate.
TRI_OBJECT = ("edge_thumb_index", "edge_thumb_middle")
FORMAT = "grasplab-pose-gmm/1"


@dataclass(frozen=True)
class PoseModel:
    """A GMM Omega over G = <R, Q> in normalised units, with the GMR of R given Q.

    Features are normalised before the fit as seed 001 sec. III says: zero mean, range
    [-1, 1] (x_n = (x - offset) / scale). The first len(controllable) dimensions are R, the
    rest Q.

    Attributes:
        controllable: names of R, in order.
        object_features: names of Q, in order.
        weights: pi_i, shape (m,).
        means: mu_i in normalised units, shape (m, D).
        covariances: Sigma_i in normalised units, shape (m, D, D).
        offset: per-feature mean removed before the fit, shape (D,).
        scale: per-feature half range after removing the mean, shape (D,).
    """

    controllable: tuple[str, ...]
    object_features: tuple[str, ...]
    weights: np.ndarray
    means: np.ndarray
    covariances: np.ndarray
    offset: np.ndarray
    scale: np.ndarray
    # Derived once in __post_init__: full and Q-block inverses and log determinants, and the
    # regression matrices Sigma_rq Sigma_qq^-1 of each component's conditional mean.
    _inv: np.ndarray = field(init=False, repr=False, compare=False)
    _logdet: np.ndarray = field(init=False, repr=False, compare=False)
    _inv_qq: np.ndarray = field(init=False, repr=False, compare=False)
    _logdet_qq: np.ndarray = field(init=False, repr=False, compare=False)
    _gain: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        m, d = self.means.shape
        if d != len(self.controllable) + len(self.object_features):
            raise ValueError(f"pose model: {d} dimensions but {len(self.names)} feature names")
        if self.weights.shape != (m,) or self.covariances.shape != (m, d, d):
            raise ValueError("pose model: weights, means and covariances disagree in shape")
        nr = len(self.controllable)
        # Plain float arithmetic, no LAPACK or BLAS (whose last digits differ between CPUs):
        # the model answers the same on every machine.
        inv_qq, logdet_qq = _inverses(self.covariances[:, nr:, nr:])
        inv, logdet = _inverses(self.covariances)
        gain = np.sum(self.covariances[:, :nr, nr:, None] * inv_qq[:, None, :, :], axis=2)
        object.__setattr__(self, "_inv_qq", inv_qq)
        object.__setattr__(self, "_logdet_qq", logdet_qq)
        object.__setattr__(self, "_gain", gain)
        object.__setattr__(self, "_inv", inv)
        object.__setattr__(self, "_logdet", logdet)

    @property
    def names(self) -> tuple[str, ...]:
        return self.controllable + self.object_features

    @property
    def n_components(self) -> int:
        return int(self.weights.shape[0])

    def normalise(self, x: np.ndarray) -> np.ndarray:
        return (np.asarray(x, dtype=float) - self.offset) / self.scale

    def log_likelihood(self, g: Sequence[float] | np.ndarray) -> float:
        """log p(G* | Omega) of eq. 9, for G* in original units (density of the normalised
        features: a relative stability score, comparable between poses of one model)."""
        z = self.normalise(np.asarray(g, dtype=float))
        diff = z[None, :] - self.means
        maha = _quadratic(diff, self._inv)
        d = z.shape[0]
        logn = -0.5 * (maha + self._logdet + d * math.log(2.0 * math.pi))
        return float(_logsumexp(_log(self.weights) + logn))

    def regress(self, q: Sequence[float] | np.ndarray) -> np.ndarray:
        """R* = E[R | Q = q, Omega] in closed form (GMR, seed 001 sec. II-D, refs [8] [9]):

            h_i(q) = pi_i N(q | mu_q,i, S_qq,i) / sum_j pi_j N(q | mu_q,j, S_qq,j)
            R* = sum_i h_i(q) (mu_r,i + S_rq,i S_qq,i^-1 (q - mu_q,i))

        q and the result are in original units."""
        nr = len(self.controllable)
        zq = (np.asarray(q, dtype=float) - self.offset[nr:]) / self.scale[nr:]
        dq = zq[None, :] - self.means[:, nr:]
        maha = _quadratic(dq, self._inv_qq)
        logh = _log(self.weights) - 0.5 * (maha + self._logdet_qq)
        h = np.array([math.exp(v) for v in (logh - _logsumexp(logh)).tolist()])
        cond = self.means[:, :nr] + np.sum(self._gain * dq[:, None, :], axis=2)
        zr = np.sum(h[:, None] * cond, axis=0)
        return zr * self.scale[:nr] + self.offset[:nr]

    def query_sigma(self, q: Sequence[float] | np.ndarray) -> float:
        """How far Q = q lies from the demonstrations: the Mahalanobis distance to the
        nearest component's Q marginal (in standard deviations)."""
        nr = len(self.controllable)
        zq = (np.asarray(q, dtype=float) - self.offset[nr:]) / self.scale[nr:]
        dq = zq[None, :] - self.means[:, nr:]
        maha = _quadratic(dq, self._inv_qq)
        return float(np.sqrt(np.min(maha)))

    def to_dict(self) -> dict[str, object]:
        return {
            "format": FORMAT,
            "controllable": list(self.controllable),
            "object_features": list(self.object_features),
            "weights": self.weights.tolist(),
            "means": self.means.tolist(),
            "covariances": self.covariances.tolist(),
            "offset": self.offset.tolist(),
            "scale": self.scale.tolist(),
        }

    @classmethod
    def from_dict(cls, d: dict[str, object]) -> PoseModel:
        if d.get("format") != FORMAT:
            raise ValueError(f"pose model: format {d.get('format')!r}, expected {FORMAT!r}")

        def arr(key: str) -> np.ndarray:
            return np.asarray(d[key], dtype=float)

        return cls(
            controllable=_names(d["controllable"]),
            object_features=_names(d["object_features"]),
            weights=arr("weights"),
            means=arr("means"),
            covariances=arr("covariances"),
            offset=arr("offset"),
            scale=arr("scale"),
        )

    def save(self, path: str | Path) -> None:
        """Write the model as .json (text) or .npz (arrays, no pickle)."""
        p = Path(path)
        if p.suffix == ".npz":
            np.savez(
                p,
                format=np.array(FORMAT),
                controllable=np.array(self.controllable, dtype=str),
                object_features=np.array(self.object_features, dtype=str),
                weights=self.weights,
                means=self.means,
                covariances=self.covariances,
                offset=self.offset,
                scale=self.scale,
            )
            return
        p.write_text(json.dumps(self.to_dict(), indent=1))

    @classmethod
    def load(cls, path: str | Path) -> PoseModel:
        """Read a model written by save(); .npz files are opened with allow_pickle=False."""
        p = Path(path)
        if p.suffix == ".npz":
            with np.load(p, allow_pickle=False) as z:
                d: dict[str, object] = {k: z[k].tolist() for k in z.files}
            return cls.from_dict(d)
        return cls.from_dict(json.loads(p.read_text()))


def _names(v: object) -> tuple[str, ...]:
    if not isinstance(v, list | tuple):
        raise ValueError(f"pose model: expected a list of feature names, got {v!r}")
    return tuple(str(n) for n in v)


def _logsumexp(x: np.ndarray) -> float:
    top = float(np.max(x))
    return top + math.log(sum(math.exp(v - top) for v in x.tolist()))


def _log(x: np.ndarray) -> np.ndarray:
    """log element by element by libm (numpy's vectorised log takes other code paths, and
    digits, on CPUs with AVX-512)."""
    return np.array([math.log(v) for v in x.tolist()])


def _quadratic(d: np.ndarray, inv: np.ndarray) -> np.ndarray:
    """d_k^T A_k d_k per component k, by products and sums in a fixed order (no BLAS)."""
    return np.sum(np.sum(d[:, :, None] * inv, axis=1) * d, axis=1)


def _inverses(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inverse and log |det| of each matrix a[k] (small, positive definite) by Gauss-Jordan
    elimination with partial pivoting, in plain float arithmetic."""
    inv = np.empty_like(a, dtype=float)
    logdet = np.empty(a.shape[0])
    n = a.shape[1]
    for k, mat in enumerate(a.tolist()):
        rows = [row + [1.0 if i == j else 0.0 for j in range(n)] for i, row in enumerate(mat)]
        total = 0.0
        for col in range(n):
            piv = max(range(col, n), key=lambda r: abs(rows[r][col]))
            rows[col], rows[piv] = rows[piv], rows[col]
            p = rows[col][col]
            total += math.log(abs(p))
            rows[col] = [v / p for v in rows[col]]
            for r in range(n):
                f = rows[r][col]
                if r != col and f != 0.0:
                    rows[r] = [v - f * w for v, w in zip(rows[r], rows[col], strict=True)]
        inv[k] = [row[n:] for row in rows]
        logdet[k] = total
    return inv, logdet


def normalisation(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Seed 001 sec. III: zero mean and range [-1, 1]; a constant feature keeps scale 1."""
    offset = x.mean(axis=0)
    scale = np.abs(x - offset).max(axis=0)
    scale[scale < 1e-12] = 1.0
    return offset, scale


def fit_pose_model(
    features: np.ndarray,
    controllable: Sequence[str],
    object_features: Sequence[str],
    max_components: int = 4,
    seed: int = 0,
    reg_covar: float = 1e-3,
) -> tuple[PoseModel, dict[int, float]]:
    """Fit Omega by EM with the number of components m chosen by BIC (seed 001 sec. III).

    Args:
        features: one row per stable grasp, columns controllable then object features.
        controllable: names of R.
        object_features: names of Q.
        max_components: the largest m tried (never more than the number of rows).
        seed: EM initialisation seed.
        reg_covar: added to the covariance diagonals in normalised units (a floor for
            features that barely vary across the demonstrations).

    Returns:
        the model and the BIC of every m tried.
    """
    from sklearn.mixture import GaussianMixture  # only the fit needs scikit-learn

    x = np.asarray(features, dtype=float)
    if x.ndim != 2 or x.shape[1] != len(controllable) + len(object_features):
        raise ValueError(
            f"features: shape {x.shape}, expected (n, {len(controllable) + len(object_features)})"
        )
    if x.shape[0] < 2:
        raise ValueError(f"features: {x.shape[0]} rows; at least 2 stable grasps are needed")
    offset, scale = normalisation(x)
    z = (x - offset) / scale
    bic: dict[int, float] = {}
    best: GaussianMixture | None = None
    best_bic = math.inf
    for m in range(1, min(max_components, x.shape[0]) + 1):
        gmm = GaussianMixture(
            m, covariance_type="full", reg_covar=reg_covar, n_init=3, random_state=seed
        ).fit(z)
        bic[m] = float(gmm.bic(z))
        if bic[m] < best_bic:
            best, best_bic = gmm, bic[m]
    assert best is not None
    model = PoseModel(
        controllable=tuple(controllable),
        object_features=tuple(object_features),
        weights=_kept(best.weights_),
        means=_kept(best.means_),
        covariances=_kept(best.covariances_),
        offset=offset,
        scale=scale,
    )
    return model, bic


def _kept(a: np.ndarray) -> np.ndarray:
    """A fitted array to 9 significant digits: scikit-learn's EM runs on the CPU's BLAS
    kernel, and its last digits differ between machines; rounded, the model is the same
    unless a value falls within that difference of a rounding boundary."""
    flat = [float(f"{v:.9g}") for v in np.asarray(a, dtype=float).ravel().tolist()]
    return np.array(flat).reshape(np.shape(a))
