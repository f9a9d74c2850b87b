"""Reading files from elsewhere at a bounded cost: ``.npz`` archives, JSON, net shapes.

Every file tcl_sb3 reads that may come from someone else (a learned constraint or reward,
a feature constraint, a shipped expert's weights, a demonstrations dataset) goes through
this module. Each reader checks what a file *claims* against the caps below before it
allocates anything the file asks for:

* an ``.npz`` archive: the number of entries and their uncompressed sizes from the zip
  directory, then each entry's npy header (``numpy.lib.format.read_magic`` /
  ``read_array_header_*``: shape and dtype) -- nothing is decompressed beyond the headers
  until every entry has passed, and pickled (object) arrays are refused;
* JSON text: its length and its nesting depth (scanned before parsing, so a deeply nested
  document is a ``ValueError``, not a ``RecursionError``), and NaN / infinity are refused
  unless asked for;
* a network described by a file: its depth and parameter count, from the shapes alone
  (:func:`mlp_parameter_shapes`), so a loader compares them with the stored weights'
  headers before it builds anything.

A file over a cap, or malformed, raises ``ValueError`` naming the file, the cap and the
fix. The caps are far above what tcl_sb3 writes (TCL's constraint of two ``[64, 64]`` nets
is a 46 KB archive of 13 entries with under 1 KB of JSON, nested 5 levels) and far below
what would exhaust a laptop; raise them here if a trusted file of yours needs more.
"""

from __future__ import annotations

import itertools
import json
import math
import os
import re
import zipfile
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

#: Most entries in an ``.npz`` archive (tcl_sb3 writes one per weight tensor plus a
#: metadata entry: 13 for TCL's two-net constraint). Bounds the zip directory's size.
MAX_NPZ_ENTRIES = 1024

#: Most bytes of an ``.npz`` archive's entries once uncompressed, headers included, as the
#: zip directory states them and as the npy headers declare (256 MiB; tcl_sb3's files are
#: kilobytes). A loader checks the nets it builds against the stored weights' shapes, so
#: this also bounds the nets' parameters (a policy loader also builds untrained critics of
#: the actor's shape, see :func:`tcl_sb3.experts.load_policy_weights`).
MAX_NPZ_BYTES = 256 * 2**20

#: Longest JSON text read from a file: a metadata entry, a dataset's ``state.json`` or
#: ``dataset_info.json``, one step's info of a demonstrations dataset (1 MiB).
MAX_JSON_BYTES = 2**20

#: Deepest nesting of JSON arrays and objects (tcl_sb3's metadata nests 5 levels; Python's
#: parser recurses once per level, so the depth is checked before parsing).
MAX_JSON_DEPTH = 64

#: Most hidden layers of a network built from a file.
MAX_HIDDEN_LAYERS = 16

#: Most parameters of one network built from a file (2**22 = 4,194,304, 16 MiB of float32,
#: e.g. a [1024, 1024, 1024] MLP; the paper's nets, [64, 64] to [256, 256], have under
#: 70,000).
MAX_NET_PARAMETERS = 2**22

#: dtypes accepted for stored weights (what torch's float32 / float64 tensors save as).
WEIGHT_DTYPES = ("float32", "float64")

#: Zip bookkeeping allowed on disk beyond :data:`MAX_NPZ_BYTES` (headers, the directory).
_ZIP_SLACK_BYTES = 2**20

#: npy format versions read (1.0 and 2.0 are what ``np.save`` writes for plain arrays).
_NPY_VERSIONS = ((1, 0), (2, 0))

#: dtype kinds read from an archive: booleans, integers, floats and unicode text.
_DTYPE_KINDS = "biufU"

_JSON_STRING = re.compile(r'"(?:[^"\\]|\\.)*"', re.DOTALL)


def _size(nbytes: int) -> str:
    """``nbytes`` for a message (``"3.7 GiB"``)."""
    value = float(nbytes)
    for unit in ("B", "KiB", "MiB", "GiB", "TiB"):
        if value < 1024 or unit == "TiB":
            return f"{value:.0f} {unit}" if unit == "B" else f"{value:.1f} {unit}"
        value /= 1024
    raise AssertionError("unreachable")


def _over_cap(what: str, claim: str, cap_name: str, cap: str) -> ValueError:
    return ValueError(
        f"{what}: {claim}, over the cap {cap_name} = {cap} of tcl_sb3.common.safe_load. Files "
        "tcl_sb3 writes are far smaller, so this one is corrupt or crafted; if you trust it "
        f"and need more, raise tcl_sb3.common.safe_load.{cap_name}."
    )


# ---------------------------------------------------------------------------- JSON
def json_depth(text: str) -> int:
    """The deepest nesting of arrays and objects in JSON ``text`` (strings ignored).

    Linear in the text's length and without recursion; meant for text that has passed the
    length cap. For text that is not JSON the result is a bound, not an exact depth.
    """
    if text.count("[") + text.count("{") == 0:
        return 0
    stripped = _JSON_STRING.sub("", text).encode("utf-8", errors="replace")
    codes = np.frombuffer(stripped, dtype=np.uint8)
    steps = np.isin(codes, (ord("["), ord("{"))).astype(np.int64) - np.isin(
        codes, (ord("]"), ord("}"))
    ).astype(np.int64)
    return int(np.cumsum(steps).max(initial=0))


def _refuse_constant(name: str) -> float:
    raise ValueError(f"{name} is not a finite number")


def loads_json(
    text: str,
    *,
    what: str,
    max_bytes: int = MAX_JSON_BYTES,
    max_depth: int = MAX_JSON_DEPTH,
    allow_nan: bool = False,
) -> Any:
    """Parse JSON text from a file, within the length and depth caps.

    Args:
        text: The text.
        what: What it is, for the message (``"'c.npz' metadata"``).
        max_bytes: Cap on the length (characters).
        max_depth: Cap on the nesting of arrays and objects.
        allow_nan: Whether ``NaN`` / ``Infinity`` (and numbers that overflow to them) are
            accepted.

    Returns:
        The parsed value.

    Raises:
        ValueError: If the text is too long, too deep or not JSON.
    """
    if not isinstance(text, str):
        raise ValueError(f"{what} must be JSON text, got {type(text).__name__}.")
    if len(text) > max_bytes:
        raise _over_cap(
            what, f"JSON text of {len(text):,} characters", "MAX_JSON_BYTES", f"{max_bytes:,}"
        )
    # Depth <= the number of opening brackets: scan only text that could be too deep
    depth = json_depth(text) if text.count("[") + text.count("{") > max_depth else 0
    if depth > max_depth:
        raise _over_cap(
            what, f"JSON nested {depth:,} levels deep", "MAX_JSON_DEPTH", str(max_depth)
        )
    hooks: dict[str, Any] = {}
    if not allow_nan:

        def parse_float(literal: str) -> float:
            value = float(literal)
            if not math.isfinite(value):
                raise ValueError(f"{literal} overflows to {value}")
            return value

        hooks = {"parse_constant": _refuse_constant, "parse_float": parse_float}
    try:
        return json.loads(text, **hooks)
    except (ValueError, RecursionError) as error:  # JSONDecodeError is a ValueError
        raise ValueError(f"{what} is not JSON: {error}") from None


def read_json_file(
    path: str | os.PathLike[str], *, what: str | None = None, max_bytes: int = MAX_JSON_BYTES
) -> Any:
    """Read a JSON file within the caps of :func:`loads_json` (its size is checked first).

    Args:
        path: The file.
        what: What it is, for the message (default: the path).
        max_bytes: Cap on the file's size.

    Returns:
        The parsed value.

    Raises:
        ValueError: If the file is over the cap, not UTF-8 or not JSON.
        FileNotFoundError: If there is no file.
    """
    path = Path(path)
    label = what or repr(str(path))
    size = path.stat().st_size
    if size > max_bytes:
        raise _over_cap(label, f"a JSON file of {_size(size)}", "MAX_JSON_BYTES", _size(max_bytes))
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as error:
        raise ValueError(f"{label} is not UTF-8 text: {error}") from None
    return loads_json(text, what=label, max_bytes=max_bytes)


# ---------------------------------------------------------------------------- npz
@dataclass(frozen=True)
class ArrayHeader:
    """What an npy header declares: the array's shape and dtype.

    Attributes:
        shape: The shape.
        dtype: The dtype.
        nbytes: The bytes the array needs.
    """

    shape: tuple[int, ...]
    dtype: np.dtype[Any]

    @property
    def nbytes(self) -> int:
        """Bytes the array needs (Python integers: no overflow on hostile shapes)."""
        return math.prod(self.shape) * self.dtype.itemsize


class NpzArchive:
    """An ``.npz`` archive opened for reading at a bounded cost (a context manager).

    Opening reads the zip directory and every entry's npy header, and checks them against
    :data:`MAX_NPZ_ENTRIES` and :data:`MAX_NPZ_BYTES`: each entry must be a plain array
    (no pickled objects, no structured dtype) whose declared size is the size the zip
    directory states. Arrays are read only by :meth:`array`, after the caller has checked
    :attr:`headers` against what it expects (:meth:`check_shapes`).

    Args:
        path: The file.
        what: How errors start (``"'c.npz' is not a LearnedConstraint file ..."``); a
            problem is reported as ``"{what} ({problem})."``.

    Attributes:
        headers: Entry name (without ``.npy``) -> its :class:`ArrayHeader`, in file order.

    Raises:
        ValueError: If the file is not an ``.npz`` archive of plain arrays, or is over a cap.
        FileNotFoundError: If there is no file.
    """

    def __init__(self, path: str | os.PathLike[str], *, what: str) -> None:
        self.path = Path(path)
        self.what = what
        self.headers: dict[str, ArrayHeader] = {}
        if not self.path.exists():
            raise FileNotFoundError(f"No file at {str(self.path)!r}.")
        if not self.path.is_file():
            raise self.error("it is a directory, not a file")
        size = self.path.stat().st_size
        if size > MAX_NPZ_BYTES + _ZIP_SLACK_BYTES:
            raise _over_cap(
                self.what, f"a file of {_size(size)}", "MAX_NPZ_BYTES", _size(MAX_NPZ_BYTES)
            )
        try:
            with self.path.open("rb") as file:
                if file.read(6) == b"\x93NUMPY":
                    raise self.error("it holds a single array, not an .npz archive")
            self._zip = zipfile.ZipFile(self.path)
        except (zipfile.BadZipFile, EOFError) as error:
            raise self.error(f"not an .npz archive: {error}") from None
        except OSError as error:
            raise self.error(f"unreadable: {error}") from None
        try:
            self._infos = self._check_directory()
            for name, info in self._infos.items():
                self.headers[name] = self._read_header(name, info)
        except BaseException:
            self._zip.close()
            raise

    def error(self, problem: str) -> ValueError:
        """A ``ValueError`` for ``problem`` in this file."""
        return ValueError(f"{self.what} ({problem}).")

    def _check_directory(self) -> dict[str, zipfile.ZipInfo]:
        infos = self._zip.infolist()
        if len(infos) > MAX_NPZ_ENTRIES:
            raise _over_cap(
                self.what, f"{len(infos):,} entries", "MAX_NPZ_ENTRIES", f"{MAX_NPZ_ENTRIES:,}"
            )
        total = sum(info.file_size for info in infos)
        if total > MAX_NPZ_BYTES:
            raise _over_cap(
                self.what,
                f"entries of {_size(total)} uncompressed (zip directory)",
                "MAX_NPZ_BYTES",
                _size(MAX_NPZ_BYTES),
            )
        entries: dict[str, zipfile.ZipInfo] = {}
        for info in infos:
            if not info.filename.endswith(".npy"):
                raise self.error(f"entry {info.filename!r} is not an array (.npy)")
            name = info.filename[: -len(".npy")]
            if name in entries:
                raise self.error(f"entry {info.filename!r} appears twice")
            entries[name] = info
        return entries

    def _read_header(self, name: str, info: zipfile.ZipInfo) -> ArrayHeader:
        version: tuple[int, int] | None = None
        try:
            with self._zip.open(info) as member:
                version = np.lib.format.read_magic(member)
                if version in _NPY_VERSIONS:
                    read = (
                        np.lib.format.read_array_header_1_0
                        if version == (1, 0)
                        else np.lib.format.read_array_header_2_0
                    )
                    shape, _, dtype = read(member)
                    header_bytes = member.tell()
        except ValueError as error:
            raise self.error(f"entry {name!r} has a malformed npy header: {error}") from None
        except (OSError, EOFError, zipfile.BadZipFile, NotImplementedError, RuntimeError) as error:
            raise self.error(f"entry {name!r} is unreadable: {error}") from None
        if version not in _NPY_VERSIONS:
            raise self.error(f"entry {name!r} has npy format version {version}")
        if dtype.hasobject or dtype.fields is not None or dtype.kind not in _DTYPE_KINDS:
            raise self.error(
                f"entry {name!r} has dtype {dtype}; only plain boolean, numeric and text "
                "arrays are read (object arrays would need pickle)"
            )
        header = ArrayHeader(tuple(int(n) for n in shape), dtype)
        if header.nbytes > MAX_NPZ_BYTES:
            raise _over_cap(
                self.what,
                f"entry {name!r} declares shape {header.shape} of {dtype} ({_size(header.nbytes)})",
                "MAX_NPZ_BYTES",
                _size(MAX_NPZ_BYTES),
            )
        if header_bytes + header.nbytes != info.file_size:
            raise self.error(
                f"entry {name!r} declares {header.nbytes:,} bytes of data (shape "
                f"{header.shape}, {dtype}) but holds {info.file_size - header_bytes:,}: the "
                "file is truncated or corrupt"
            )
        return header

    def array(self, name: str) -> np.ndarray:
        """Read the array of entry ``name`` (its size was checked when the file was opened).

        Raises:
            ValueError: If there is no such entry or its data is corrupt.
        """
        if name not in self._infos:
            raise self.error(f"no entry {name!r}")
        try:
            with self._zip.open(self._infos[name]) as member:
                array: np.ndarray = np.lib.format.read_array(member, allow_pickle=False)
        except (ValueError, OSError, EOFError, zipfile.BadZipFile) as error:
            raise self.error(f"entry {name!r} is unreadable: {error}") from None
        return array

    def json(self, name: str = "metadata") -> Any:
        """Parse entry ``name``, a 0-d text array, as JSON (:func:`loads_json`).

        Raises:
            ValueError: If there is no such text entry, or it is over a cap or not JSON.
        """
        header = self.headers.get(name)
        if header is None or header.dtype.kind != "U" or header.shape != ():
            raise self.error(f"no JSON {name!r} entry")
        chars = header.dtype.itemsize // 4
        if chars > MAX_JSON_BYTES:
            raise _over_cap(
                self.what,
                f"a {name!r} entry of {chars:,} characters",
                "MAX_JSON_BYTES",
                f"{MAX_JSON_BYTES:,}",
            )
        try:
            return loads_json(str(self.array(name)), what=f"its {name!r} entry")
        except ValueError as error:
            raise self.error(str(error)) from None

    def check_shapes(
        self,
        expected: Mapping[str, Sequence[int]],
        *,
        prefix: str = "",
        dtypes: Sequence[str] = WEIGHT_DTYPES,
    ) -> None:
        """Check that the entries under ``prefix`` are exactly ``expected``, shape for shape.

        With the default ``dtypes`` (``float32``, ``float64``) a net built to these shapes
        in ``float32`` needs no more memory than the stored weights, which
        :data:`MAX_NPZ_BYTES` bounds.

        Args:
            expected: Entry name (without ``prefix``) -> the shape the reader needs.
            prefix: The entries' common prefix (``"reward."``).
            dtypes: The dtypes accepted for the entries.

        Raises:
            ValueError: On a missing or extra entry, a shape that differs or another dtype.
        """
        stored = {
            key[len(prefix) :]: header
            for key, header in self.headers.items()
            if key.startswith(prefix)
        }
        if set(stored) != set(expected):
            raise self.error(
                f"{prefix or 'the file '}has weights {sorted(stored)}, its architecture needs "
                f"{sorted(expected)}"
            )
        for key, shape in expected.items():
            if stored[key].shape != tuple(shape):
                raise self.error(
                    f"weight {prefix}{key} has shape {stored[key].shape}, the architecture "
                    f"needs {tuple(shape)}"
                )
            if stored[key].dtype.name not in dtypes:
                raise self.error(
                    f"weight {prefix}{key} has dtype {stored[key].dtype}, weights are one of "
                    f"{list(dtypes)}"
                )

    def close(self) -> None:
        """Close the archive."""
        self._zip.close()

    def __enter__(self) -> NpzArchive:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()


# ---------------------------------------------------------------------------- fields
def json_int_list(value: Any, *, name: str, minimum: int) -> list[int]:
    """A JSON field that must be a list of integers ``>= minimum`` (``bool`` is not one).

    Raises:
        ValueError: Naming ``name`` and the value.
    """
    if not (
        isinstance(value, list)
        and all(isinstance(v, int) and not isinstance(v, bool) and v >= minimum for v in value)
    ):
        text = repr(value)
        raise ValueError(
            f"{name} must be a list of integers >= {minimum}, got "
            f"{text if len(text) <= 100 else text[:100] + '...'}"
        )
    return list(value)


def json_finite(value: Any, *, name: str) -> float:
    """A JSON field that must be a finite number (``bool`` is not one).

    Raises:
        ValueError: Naming ``name`` and the value.
    """
    if not (
        isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
    ):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    return float(value)


# ---------------------------------------------------------------------------- nets
def mlp_parameter_shapes(
    in_dim: int, hidden_sizes: Sequence[int], out_dim: int, *, what: str
) -> list[tuple[tuple[int, int], tuple[int]]]:
    """The ``(weight, bias)`` shapes of an MLP's linear layers, within the net caps.

    Computed from the sizes alone, so that a loader can compare them with a file's stored
    weights before building a net.

    Args:
        in_dim: Input size.
        hidden_sizes: Hidden widths.
        out_dim: Output size.
        what: The net, for the message.

    Returns:
        One ``((out, in), (out,))`` pair per linear layer, input to output.

    Raises:
        ValueError: If a size is not a positive integer, or the net is over
            :data:`MAX_HIDDEN_LAYERS` or :data:`MAX_NET_PARAMETERS`.
    """
    sizes = [in_dim, *hidden_sizes, out_dim]
    if not all(isinstance(s, int) and not isinstance(s, bool) and s >= 1 for s in sizes):
        raise ValueError(f"{what}: layer sizes must be integers >= 1, got {sizes}.")
    if len(hidden_sizes) > MAX_HIDDEN_LAYERS:
        raise _over_cap(
            what, f"{len(hidden_sizes)} hidden layers", "MAX_HIDDEN_LAYERS", str(MAX_HIDDEN_LAYERS)
        )
    layers = [((b, a), (b,)) for a, b in itertools.pairwise(sizes)]
    n_parameters = sum(w[0] * w[1] + b[0] for w, b in layers)
    if n_parameters > MAX_NET_PARAMETERS:
        raise _over_cap(
            what,
            f"a net of layer sizes {sizes} has {n_parameters:,} parameters",
            "MAX_NET_PARAMETERS",
            f"{MAX_NET_PARAMETERS:,}",
        )
    return layers


__all__ = [
    "MAX_HIDDEN_LAYERS",
    "MAX_JSON_BYTES",
    "MAX_JSON_DEPTH",
    "MAX_NET_PARAMETERS",
    "MAX_NPZ_BYTES",
    "MAX_NPZ_ENTRIES",
    "WEIGHT_DTYPES",
    "ArrayHeader",
    "NpzArchive",
    "json_depth",
    "json_finite",
    "json_int_list",
    "loads_json",
    "mlp_parameter_shapes",
    "read_json_file",
]
