"""duofm: Deep Orientation-Aware Functional Maps (DUO-FM, Donati, Corman & Ovsjanikov,
CVPR 2022) in Rust, for Python.

Mesh operators and spectra (the arrays of ``duofm operators`` / ``duofm spectrum``, sparse
ones as ``scipy.sparse.csr_matrix``), a drop-in for DiffusionNet's ``compute_operators``,
DiffusionNet features from a trained model, and orientation-aware matching of two meshes
with a health report. NumPy arrays in and out; the work runs in Rust with the GIL
released, and errors are raised as :class:`DuofmError` (a ``ValueError``) with the library's
message.

>>> import duofm
>>> V, F = duofm.read_mesh("a.off")
>>> s = duofm.spectrum(V, F, k=128, kq=20)
>>> m = duofm.match("a.off", "b.off")
>>> m.map[:5], m.health["mirrored"]
"""

from __future__ import annotations

import io
import json
import os
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Tuple, Union

import numpy as np
import scipy.sparse

from . import _duofm
from ._duofm import DuofmError, WORKING_VERTICES

__all__ = [
    "DuofmError",
    "Match",
    "Model",
    "WORKING_VERTICES",
    "compute_operators",
    "demo_pair",
    "match",
    "operators",
    "read_mesh",
    "spectrum",
]

__version__ = "0.1.0"

#: A mesh given to :func:`match` or :meth:`Model.features`: a file path, or a
#: ``(vertices, faces)`` pair of arrays.
MeshLike = Union[str, "os.PathLike[str]", Tuple[Any, Any]]


def _mesh_bytes(vertices: Any, faces: Any) -> Tuple[bytes, bytes]:
    """``(n, 3)`` float64 vertices and ``(m, 3)`` int64 triangles as little-endian bytes."""
    v = np.ascontiguousarray(np.asarray(vertices), dtype="<f8")
    f = np.asarray(faces)
    if v.ndim != 2 or v.shape[1] != 3:
        raise DuofmError(f"vertices must have shape (n, 3), not {v.shape}")
    if f.ndim != 2 or f.shape[1] != 3:
        raise DuofmError(f"faces must have shape (m, 3) (triangles), not {f.shape}")
    if f.size and not np.issubdtype(f.dtype, np.integer):
        raise DuofmError(f"faces must be integers, not {f.dtype}")
    f = np.ascontiguousarray(f, dtype="<i8")
    return v.tobytes(), f.tobytes()


def _as_mesh(m: MeshLike, what: str) -> Tuple[bytes, bytes, str]:
    """A path or a ``(vertices, faces)`` pair as bytes, with a name for messages."""
    if isinstance(m, (str, os.PathLike)):
        v, f = read_mesh(m)
        return (*_mesh_bytes(v, f), os.fspath(m))
    try:
        vertices, faces = m
    except (TypeError, ValueError):
        raise DuofmError(f"{what}: give a mesh file path or a (vertices, faces) pair") from None
    return (*_mesh_bytes(vertices, faces), what)


def read_mesh(path: Union[str, "os.PathLike[str]"]) -> Tuple[np.ndarray, np.ndarray]:
    """Reads an OFF, OBJ, PLY or STL file as it is (polygons triangulated, nothing cleaned).

    Returns ``(vertices, faces)``: ``(n, 3)`` float64 and ``(m, 3)`` int64 (0-based).
    """
    vb, fb = _duofm.read_mesh(os.fspath(path))
    v = np.frombuffer(vb, dtype="<f8").reshape(-1, 3).copy()
    f = np.frombuffer(fb, dtype="<i8").reshape(-1, 3).copy()
    return v, f


def demo_pair(level: int = 4) -> Tuple[Tuple[np.ndarray, np.ndarray], Tuple[np.ndarray, np.ndarray]]:
    """The bundled default pair of ``duofm demo``: a five-limbed asymmetric figure and the
    same figure in another pose, with the same connectivity (the ground truth is the identity), each as
    ``(vertices, faces)``; ``10·4^level + 2`` vertices (2 562 at level 4)."""
    (va, fa), (vb, fb) = _duofm.demo_pair(int(level))

    def mesh(v: bytes, f: bytes) -> Tuple[np.ndarray, np.ndarray]:
        return (
            np.frombuffer(v, dtype="<f8").reshape(-1, 3).copy(),
            np.frombuffer(f, dtype="<i8").reshape(-1, 3).copy(),
        )

    return mesh(va, fa), mesh(vb, fb)


def _archive(data: bytes) -> Dict[str, Any]:
    """The ``.npz`` bytes as a dict: dense arrays as they are, each sparse matrix (the
    ``NAME_indptr``, ``NAME_indices``, ``NAME_data``, ``NAME_shape`` arrays) as one
    ``scipy.sparse.csr_matrix`` named ``NAME``."""
    with np.load(io.BytesIO(data), allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    out: Dict[str, Any] = {}
    for name in [k[: -len("_indptr")] for k in arrays if k.endswith("_indptr")]:
        shape = tuple(int(s) for s in arrays.pop(name + "_shape"))
        out[name] = scipy.sparse.csr_matrix(
            (
                arrays.pop(name + "_data"),
                arrays.pop(name + "_indices"),
                arrays.pop(name + "_indptr"),
            ),
            shape=shape,
        )
    out.update(arrays)
    return out


def spectrum(
    vertices: Any,
    faces: Any,
    k: int = 128,
    kq: int = 20,
    normalize: bool = True,
) -> Dict[str, Any]:
    """A mesh's whole precomputation, as ``duofm spectrum --k K --kq KQ`` writes it.

    The mesh is cleaned (duplicate and unreferenced vertices, degenerate triangles) and, with
    ``normalize``, centred and scaled to unit area. Keys (the ``.npz`` contract):
    ``vertices``, ``faces``, ``vertex_map`` (cleaned vertex → input vertex),
    ``normalization_centroid`` and ``normalization_scale`` (with ``normalize``), ``mass``
    (lumped, DiffusionNet's), ``mass_voronoi``, ``frames`` (``n × 3 × 3``: x, y, normal),
    the sparse ``L`` (weak cotan Laplacian), ``gradX``, ``gradY`` (DiffusionNet's gradient),
    ``Lconn`` (connection Laplacian) and ``gradC`` (complex gradient), then ``evals``
    (``k``), ``evecs`` (``n × k``, mass-orthonormal), ``cevals`` and ``cevecs`` (complex)
    when ``k``/``kq`` are positive.
    """
    v, f = _mesh_bytes(vertices, faces)
    if k < 0 or kq < 0:
        raise DuofmError(f"k and kq must be non-negative, not {k} and {kq}")
    return _archive(_duofm.precompute(v, f, int(k), int(kq), bool(normalize)))


def operators(vertices: Any, faces: Any, normalize: bool = True) -> Dict[str, Any]:
    """The operators alone (:func:`spectrum` with ``k = kq = 0``), as ``duofm operators``."""
    return spectrum(vertices, faces, k=0, kq=0, normalize=normalize)


def _is_torch(x: Any) -> bool:
    return type(x).__module__.startswith("torch")


def compute_operators(verts: Any, faces: Any, k_eig: int, normals: Any = None):
    """A drop-in for DiffusionNet's ``diffusion_net.geometry.compute_operators``.

    Returns ``(frames, massvec, L, evals, evecs, gradX, gradY)`` computed as DiffusionNet
    does (potpourri3d's cotan Laplacian and vertex areas plus ``1e-8`` of their mean, the
    ``k_eig`` smallest eigenpairs of ``L + 1e-8 I`` against the mass, clipped at 0, and its
    tangent frames and gradients), on the coordinates as given (no normalisation). With
    ``torch`` tensors in, torch tensors out (sparse ones as coalesced COO, in ``verts``'
    dtype and device), as DiffusionNet; with NumPy arrays in, NumPy arrays and
    ``scipy.sparse.csr_matrix`` out.

    Meshes only (DiffusionNet's point-cloud branch is not provided), and ``normals`` must be
    ``None`` (the vertex normals are computed as DiffusionNet computes them).
    """
    if normals is not None:
        raise DuofmError("compute_operators: normals= is not supported; leave it None")
    torch_in = _is_torch(verts)
    v = verts.detach().cpu().numpy() if torch_in else np.asarray(verts)
    f = faces.detach().cpu().numpy() if _is_torch(faces) else np.asarray(faces)
    if f.size == 0:
        raise DuofmError("compute_operators: point clouds (no faces) are not supported")
    s = spectrum(v, f, k=int(k_eig), kq=0, normalize=False)
    if s["vertices"].shape[0] != v.shape[0]:
        raise DuofmError(
            f"compute_operators: the mesh has {v.shape[0] - s['vertices'].shape[0]} duplicate or "
            "unreferenced vertices; clean it first (duofm.spectrum does and returns vertex_map)"
        )
    n = v.shape[0]
    evals = s.get("evals", np.zeros(0))
    evecs = s.get("evecs", np.zeros((n, 0)))
    out = (s["frames"], s["mass"], s["L"], evals, evecs, s["gradX"], s["gradY"])
    if not torch_in:
        return out
    import torch

    dev, dt = verts.device, verts.dtype

    def dense(a):
        return torch.from_numpy(np.ascontiguousarray(a)).to(device=dev, dtype=dt)

    def sparse(a):
        c = a.tocoo()
        idx = torch.from_numpy(np.vstack((c.row, c.col)).astype(np.int64))
        val = torch.from_numpy(c.data)
        return torch.sparse_coo_tensor(idx, val, c.shape).coalesce().to(device=dev, dtype=dt)

    frames, mass, L, evals, evecs, gx, gy = out
    return (dense(frames), dense(mass), sparse(L), dense(evals), dense(evecs), sparse(gx), sparse(gy))


class Model:
    """A DiffusionNet feature extractor: the shipped FAUST model or one from ``duofm train``."""

    def __init__(self, native: "_duofm.Model"):
        self._native = native

    @classmethod
    def load(cls, path: Optional[Union[str, "os.PathLike[str]"]] = None) -> "Model":
        """Loads a ``.safetensors`` model, or the shipped model when ``path`` is None."""
        return cls(_duofm.Model.load(None if path is None else os.fspath(path)))

    @property
    def channels(self) -> Tuple[int, int]:
        """``(c_in, c_out)``: WKS channels in, feature channels out."""
        return self._native.channels

    def features(self, shape: MeshLike) -> np.ndarray:
        """Per-vertex features of a mesh (a path or ``(vertices, faces)``): the mesh is cleaned,
        scaled to unit area and its 128 Laplacian eigenpairs computed, as ``duofm match``
        does. Returns an ``(n, c_out)`` float32 array, one row per vertex as given."""
        v, f, name = _as_mesh(shape, "mesh")
        b, d = self._native.features(v, f, name)
        return np.frombuffer(b, dtype="<f4").reshape(-1, d).copy()


_SHIPPED: Optional[Model] = None


def _shipped() -> Model:
    global _SHIPPED
    if _SHIPPED is None:
        _SHIPPED = Model.load()
    return _SHIPPED


@dataclass
class Match:
    """The result of :func:`match`."""

    #: One 0-based vertex index of B per vertex of A (uint32), in A's order: the contents
    #: of ``duofm match``'s MAP.txt.
    map: np.ndarray
    #: The map's health report (``MAP.txt.health.json``): ``ok``, ``orientation_kept``,
    #: ``mirrored``, ``collapsed``, ``coverage``, ``stretch_median``, ``jumps``, ``loss_c``,
    #: ``loss_lap``, ``warnings``.
    health: Dict[str, Any]
    #: Vertices of the meshes the network saw (smaller than the inputs when simplified).
    working_vertices: Tuple[int, int]
    warnings: List[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        """Whether every figure of the health report is within its bounds."""
        return bool(self.health.get("ok", False))


def match(
    a: MeshLike,
    b: MeshLike,
    model: Optional[Model] = None,
    zoomout: bool = True,
    working_vertices: int = WORKING_VERTICES,
    repair: bool = True,
    adapt: int = 0,
    adapt_lr: float = 1e-4,
    adapt_seed: int = 0xD00F,
) -> Match:
    """Matches mesh ``a`` to mesh ``b`` as ``duofm match`` does.

    ``a`` and ``b`` are file paths or ``(vertices, faces)`` pairs; ``model`` defaults to the
    shipped model; ``zoomout`` refines a healthy map with ZoomOut (``False``: ``--no-zoomout``);
    meshes with more than ten times ``working_vertices`` are simplified, matched and the map
    lifted back (0: never).
    ``repair=False`` hands over the network's map even when its health report looks broken
    (``--no-repair``); ``adapt`` steps of per-pair adaptation run first (``--adapt``, with
    ``adapt_lr`` and ``adapt_seed``). ``health["repair"]`` says what the repair did.
    """
    va, fa, na = _as_mesh(a, "A")
    vb, fb, nb = _as_mesh(b, "B")
    m = model if model is not None else _shipped()
    mb, health, working = _duofm.match_pair(
        m._native,
        va,
        fa,
        vb,
        fb,
        bool(zoomout),
        int(working_vertices),
        (na, nb),
        bool(repair),
        (int(adapt), float(adapt_lr), int(adapt_seed)),
    )
    h = json.loads(health)
    return Match(
        map=np.frombuffer(mb, dtype="<u4").copy(),
        health=h,
        working_vertices=tuple(working),
        warnings=list(h.get("warnings", [])),
    )
