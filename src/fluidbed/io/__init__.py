"""Run directory outputs: snapshots (HDF5 + XDMF), checkpoints, diagnostics; atomic writes."""

from .checkpoints import CheckpointError, latest_checkpoint, latest_valid_checkpoint, read_checkpoint, write_checkpoint
from .diagnostics import CsvSeries, read_diagnostics
from .snapshots import list_snapshots, read_snapshot, write_snapshot, write_xdmf

__all__ = ["CheckpointError", "CsvSeries", "latest_checkpoint", "latest_valid_checkpoint", "list_snapshots", "read_checkpoint", "read_diagnostics",
           "read_snapshot", "write_checkpoint", "write_snapshot", "write_xdmf"]
