"""Run under mpirun by test_output_ranks.py: every rank writes its share of two arrays into one
ranked file (io/ranked_file.py), rows of uneven counts and the blocks of an uneven 3-D split,
then a second write of the same file fails on the last rank only.

    ranked_file_ranks.py FOLDER

Rank 0 prints what it reads back from the index against the arrays assembled here; every rank
prints whether the failed write raised there."""

import sys
from pathlib import Path

import h5py
import numpy as np

from fluidbed.io.ranked_file import Share, write_ranked
from fluidbed.parallel import world

ranks = world()
path = Path(sys.argv[1]) / "shares.h5"
WHOLE = (5, 4, 3)
whole = np.arange(np.prod(WHOLE), dtype=float).reshape(WHOLE)
# rank r: r + 1 rows of (r, k), and the x-slab of the whole array that begins at cut[r]
cut = np.linspace(0, WHOLE[0], ranks.size + 1).round().astype(int)
rows = np.array([[ranks.rank, k] for k in range(ranks.rank + 1)], dtype=np.int64)
block = whole[cut[ranks.rank]:cut[ranks.rank + 1]]
shares = {"rows": Share(rows), "grid/field": Share(block, (int(cut[ranks.rank]), 0, 0), WHOLE)}
shapes = write_ranked(ranks, path, shares, lambda f: f.attrs.__setitem__("label", "first"),
                      part_attrs={"rows": len(rows)})
if ranks.root:
    with h5py.File(path, "r") as f:
        expected_rows = np.array([[r, k] for r in range(ranks.size) for k in range(r + 1)])
        print("rows equal:", np.array_equal(f["rows"][...], expected_rows))
        print("field equal:", np.array_equal(f["grid/field"][...], whole))
        print("virtual:", f["rows"].is_virtual and f["grid/field"].is_virtual)
        print("part rows:", list(f.attrs["part_rows"]), "shapes:", shapes["rows"], shapes["grid/field"])
        print("parts:", len(f.attrs["parts"]))


def fail_on_last_rank():
    if ranks.rank == ranks.size - 1:
        raise OSError("no space left on the last rank's disk")


try:
    write_ranked(ranks, path, shares, lambda f: f.attrs.__setitem__("label", "second"), check=fail_on_last_rank)
    print(f"rank {ranks.rank}: the failed write did not raise")
except OSError as err:
    print(f"rank {ranks.rank} raised: {err}")
ranks.comm.Barrier()
if ranks.root:
    with h5py.File(path, "r") as f:
        print("label after the failed write:", f.attrs["label"], "; field equal:", np.array_equal(f["grid/field"][...], whole))
    print("part folders:", len(list(path.parent.glob("shares.parts-*"))))
