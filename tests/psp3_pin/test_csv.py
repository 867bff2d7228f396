"""The one CSV parser of the package (psp3_pin._csv): its rules and every error, named by line."""

import numpy as np
import pytest

from psp3_pin._csv import read_table
from psp3_pin.errors import InvalidParameter
from psp3_pin.identification import read_measurements


def table(tmp_path, text, **kw):
    path = tmp_path / "x.csv"
    path.write_text(text)
    kw.setdefault("group", ("u", "v"))
    return read_table(path, "data", "x.csv", ("t", "a"), **kw)


def test_comments_blank_lines_order_and_extra_columns(tmp_path):
    tab = table(tmp_path,
                "# a comment\n\n b , t ,a,u,v\n1,0.5,2,7,8\n# skipped\n\n3,1.5,4e-1,9,10\n")
    assert tab.columns == ("t", "a", "u", "v") and tab.has_group
    np.testing.assert_array_equal(tab.values, [[0.5, 2, 7, 8], [1.5, 0.4, 9, 10]])
    assert tab.lines.tolist() == [4, 7]
    np.testing.assert_array_equal(tab.stack("a", "t"), [[2, 0.5], [0.4, 1.5]])
    assert tab.column("v").tolist() == [8, 10]
    plain = table(tmp_path, "t,a\n0,1\n")
    assert plain.columns == ("t", "a") and not plain.has_group
    # NaN and inf are read (the callers refuse them, naming the line)
    assert np.isnan(table(tmp_path, "t,a\n0,nan\n").values[0, 1])


@pytest.mark.parametrize("text, words", [
    ("", "no header line"),
    ("# only\n\n", "no header line"),
    ("t,a,t\n0,1,2\n", "duplicate columns ['t']"),
    ("t,b\n0,1\n", "missing column(s) a; the header must name t, a (got t, b)"),
    ("t,a,u\n0,1,2\n", "has the column(s) u but not v: give all of them or none"),
    ("t,a\n0,1\n0,1,2\n", "line 3: 3 fields, the header has 2"),
    ("t,a\n0,1_0\n", "line 2: column a: cannot parse '1_0' as a number"),
    ("t,a\n0,one\n", "line 2: column a: cannot parse 'one' as a number"),
])
def test_errors_say_what_and_where(tmp_path, text, words):
    with pytest.raises(InvalidParameter) as err:
        table(tmp_path, text)
    assert words in str(err.value) and "x.csv" in str(err.value)


def test_missing_files_and_folders(tmp_path):
    with pytest.raises(InvalidParameter, match="no such file"):
        read_table(tmp_path / "none.csv", "data", "none.csv", ("t",))
    with pytest.raises(InvalidParameter, match="is a directory"):
        read_table(tmp_path, "data", "dir", ("t",))
    bad = tmp_path / "latin1.csv"
    bad.write_bytes(b"t,a\n0,\xe9\n")
    with pytest.raises(InvalidParameter, match="cannot read the CSV file"):
        read_table(bad, "data", "latin1.csv", ("t", "a"))


def test_measured_data_refuse_duplicate_columns(tmp_path):
    path = tmp_path / "m.csv"
    rows = "\n".join(f"{k * 0.01},0.5,0.5,0.5,8,8,8,9" for k in range(12))
    path.write_text("t,a1,a2,a3,tau1,tau2,tau3,tau1\n" + rows + "\n")
    with pytest.raises(InvalidParameter, match=r"duplicate columns \['tau1'\]"):
        read_measurements(path)
