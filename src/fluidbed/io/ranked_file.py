"""One HDF5 file written by every rank at once. Each rank writes its share into a file of its
own (a part); rank 0 then writes the index, whose datasets are HDF5 virtual datasets that join
the parts into whole arrays. Readers (h5py, ParaView's XDMF reader, fluidbed itself) open the
index as one file of whole arrays; no rank waits on another's writes, and no MPI-enabled HDF5
is needed (pip's h5py is serial).

The parts lie in the folder NAME.parts-TOKEN beside the index, with a fresh token at every
write: renaming the index into place is the one moment the new file replaces the old one, and
the parts of the file it replaced are removed only after that (docs/output-format.md)."""

from __future__ import annotations

import secrets
import shutil
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np

from .atomic import atomic_path


@dataclass(frozen=True)
class Share:
    """A rank's share of one whole array: rows appended in rank order (start None), or the
    block that starts at index `start` of the whole array of shape `whole`. data may be a
    function that returns the array: it is then made only when written, and freed after, so
    that a large state never exists twice at once."""
    data: np.ndarray | Callable[[], np.ndarray]
    start: tuple | None = None
    whole: tuple | None = None

    def array(self) -> np.ndarray:
        return np.ascontiguousarray(self.data() if callable(self.data) else self.data)


def parts_folder_pattern(path: Path) -> str:
    return f"{path.stem}.parts-*"


def write_ranked(ranks, path: Path, shares: dict[str, Share], write_index_extras, part_attrs: dict | None = None,
                 check=None, check_array=None) -> dict[str, tuple]:
    """Every rank writes its shares; rank 0 writes the index (write_index_extras(file) adds its
    attributes and small datasets). part_attrs: this rank's small values, stored in its part and
    stacked in the index as attributes part_<key>. check() runs first on every rank, and
    check_array(name, array) on each share before it is written; an exception on any rank,
    there or in the writes, is raised on every rank and no index is written. The row shares of
    a rank must have one row count. Returns each whole array's shape (every rank; collective)."""
    path = Path(path)
    token = ranks.comm.bcast(secrets.token_hex(4) if ranks.root else None, root=0)
    folder = path.with_name(f"{path.stem}.parts-{token}")
    part_attrs = part_attrs or {}
    failure, layout = None, {}
    try:
        if check is not None:
            check()
        layout = _write_part(folder / part_name(ranks.rank), shares, ranks.rank, part_attrs, check_array)
    except Exception as err:  # any rank's failure stops every rank, none left waiting
        failure = err
    gathered = ranks.comm.gather((failure, layout, part_attrs), root=0)
    outcome = None
    if ranks.root:
        failures = [f for f, _, _ in gathered if f is not None]
        if failures:
            outcome = (False, failures[0])
        else:
            try:
                outcome = (True, _write_index(path, folder, gathered, write_index_extras))
                remove_replaced_parts(path, keep=folder)
            except Exception as err:
                outcome = (False, err)
        if not outcome[0]:  # every rank is past its write: the parts of the failed write go
            shutil.rmtree(folder, ignore_errors=True)
    ok, value = ranks.comm.bcast(outcome, root=0)
    if not ok:
        raise value
    return value


def part_name(rank: int) -> str:
    return f"rank_{rank:05d}.h5"


def _write_part(part: Path, shares: dict[str, Share], rank: int, part_attrs: dict, check_array) -> dict:
    """The part's file; returns (shape, dtype, start, whole) of each share."""
    layout = {}
    with atomic_path(part) as tmp:
        with h5py.File(tmp, "w") as f:
            f.attrs["rank"] = rank
            for key, value in part_attrs.items():
                f.attrs[key] = value
            for name, share in shares.items():
                array = share.array()
                if check_array is not None:
                    check_array(name, array)
                f.create_dataset(name, data=array)
                layout[name] = (array.shape, array.dtype.str, share.start, share.whole)
                del array
    rows = {name: shape[0] for name, (shape, _, start, _) in layout.items() if start is None}
    if len(set(rows.values())) > 1:
        raise ValueError(f"rank {rank}'s row arrays differ in length ({rows})")
    return layout


def _whole_shape(name: str, pieces: list[tuple]) -> tuple:
    shape, _, start, whole = pieces[0]
    if start is not None:
        return tuple(whole)
    if any(tuple(p[0][1:]) != tuple(shape[1:]) for p in pieces):
        raise ValueError(f"{name}: the ranks' rows differ in shape ({[p[0] for p in pieces]})")
    return (sum(p[0][0] for p in pieces), *shape[1:])


def _write_index(path: Path, folder: Path, gathered: list, write_index_extras) -> dict[str, tuple]:
    names = list(gathered[0][1])
    shapes = {}
    with atomic_path(path) as tmp:
        with h5py.File(tmp, "w") as f:
            write_index_extras(f)
            f.attrs["parts"] = [f"{folder.name}/{part_name(r)}" for r in range(len(gathered))]
            for key in gathered[0][2]:
                f.attrs[f"part_{key}"] = np.array([attrs[key] for _, _, attrs in gathered])
            for name in names:
                pieces = [layout[name] for _, layout, _ in gathered]
                shapes[name] = _whole_shape(name, pieces)
                _virtual_dataset(f, name, pieces, shapes[name], folder)
    return shapes


def _virtual_dataset(f: h5py.File, name: str, pieces: list[tuple], whole: tuple, folder: Path) -> None:
    dtype = np.dtype(pieces[0][1])
    if int(np.prod(whole)) == 0:
        f.create_dataset(name, shape=whole, dtype=dtype)
        return
    layout = h5py.VirtualLayout(shape=whole, dtype=dtype)
    row = 0
    for rank, (shape, _, start, _) in enumerate(pieces):
        if int(np.prod(shape)) == 0:
            continue
        # a path relative to the index's folder: HDF5 looks there, so the run directory can move
        source = h5py.VirtualSource(f"{folder.name}/{part_name(rank)}", name, shape=tuple(shape))
        if start is None:
            layout[row:row + shape[0]] = source
            row += shape[0]
        else:
            layout[tuple(slice(s, s + n) for s, n in zip(start, shape))] = source
    f.create_virtual_dataset(name, layout, fillvalue=np.nan if dtype.kind == "f" else 0)


def missing_parts(f: h5py.File) -> list[str]:
    """The parts an index names that are not there (a virtual dataset would read them as fill
    values, not fail): empty for a file of one part."""
    where = Path(f.filename).parent
    return [p for p in f.attrs.get("parts", []) if not (where / p).is_file()]


def check_parts(f: h5py.File) -> None:
    missing = missing_parts(f)
    if missing:
        raise OSError(f"{f.filename} lacks {len(missing)} of its parts ({', '.join(missing[:3])}"
                      f"{' ...' if len(missing) > 3 else ''})")


def remove_replaced_parts(path: Path, keep: Path | None = None) -> None:
    """The part folders of earlier writes of this file (all of them when keep is None)."""
    for folder in path.parent.glob(parts_folder_pattern(path)):
        if folder != keep and folder.is_dir():
            shutil.rmtree(folder, ignore_errors=True)


def remove_ranked(path: Path) -> None:
    """A file and, when it is an index, its parts."""
    path.unlink(missing_ok=True)
    remove_replaced_parts(path)
