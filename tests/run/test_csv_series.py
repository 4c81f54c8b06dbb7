"""A restart rewrites the CSV series up to its checkpoint's step. Rows of a file written by an
earlier version, with fewer columns (the first ones), are kept and get NaN in the new columns;
a row torn by a crash, and rows after the step, go."""

import numpy as np

from fluidbed.io.diagnostics import COUPLING_COLUMNS, CsvSeries, read_diagnostics


def test_rows_of_an_earlier_version_are_kept_with_nan_in_the_new_columns(tmp_path):
    old = COUPLING_COLUMNS[:-1]
    path = tmp_path / "coupling.csv"
    rows = [",".join(str(v) for v in [step, *range(1, len(old))]) for step in (5, 10, 15)]
    path.write_text(",".join(old) + "\n" + "\n".join(rows) + "\n" + "20,1,2\n")  # the last row torn
    dropped = CsvSeries(path, COUPLING_COLUMNS).truncate_after(10)
    assert dropped == 2  # step 15 (after the checkpoint) and the torn row
    data = read_diagnostics(path)
    assert list(data) == list(COUPLING_COLUMNS)
    np.testing.assert_array_equal(data["step"], [5, 10])
    np.testing.assert_array_equal(data["bed_height"], [4, 4])
    assert np.all(np.isnan(data[COUPLING_COLUMNS[-1]]))
