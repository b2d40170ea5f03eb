"""Type stubs of the extension module ``duofm._duofm`` (raw little-endian bytes in and out;
the package's ``__init__`` turns them into NumPy and SciPy objects)."""

from typing import Optional, Tuple

WORKING_VERTICES: int

class DuofmError(ValueError):
    """A mesh, model or parameter duofm cannot work with; the message says which and why."""

def read_mesh(path: str) -> Tuple[bytes, bytes]:
    """``(float64 vertices, int64 faces)`` of a mesh file as read."""

def demo_pair(level: int = 4) -> Tuple[Tuple[bytes, bytes], Tuple[bytes, bytes]]:
    """``((A vertices, A faces), (B vertices, B faces))`` of ``duofm demo``'s pair."""

def precompute(
    vertices: bytes, faces: bytes, k: int, kq: int, normalize: bool, name: str = "mesh"
) -> bytes:
    """The ``.npz`` bytes of ``duofm spectrum --k K --kq KQ``."""

class Model:
    @staticmethod
    def load(path: Optional[str] = None) -> "Model":
        """A ``.safetensors`` model, or the shipped one when ``path`` is None."""
    @property
    def channels(self) -> Tuple[int, int]:
        """``(c_in, c_out)``."""
    def features(self, vertices: bytes, faces: bytes, name: str = "mesh") -> Tuple[bytes, int]:
        """``(float32 features, c_out)``, one row per given vertex."""

def match_pair(
    model: Model,
    a_vertices: bytes,
    a_faces: bytes,
    b_vertices: bytes,
    b_faces: bytes,
    zoomout: bool = True,
    working_vertices: int = ...,
    names: Tuple[str, str] = ("A", "B"),
    repair: bool = True,
    adapt: Tuple[int, float, int] = (0, 1e-4, 0xD00F),
) -> Tuple[bytes, str, Tuple[int, int]]:
    """``(uint32 map, health JSON, (working vertices of A, of B))``; ``adapt`` is
    ``(steps, learning rate, seed)``."""
