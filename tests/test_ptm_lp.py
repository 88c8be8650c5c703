import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import ptm
from tests.helpers import examples


def test_count_and_paths():
    ls = ptm.parse_lp("2\nimg/a.jpg 0 0 1\nimg/b c.jpg 0.6 0 0.8\n")
    assert ls.paths == ("img/a.jpg", "img/b c.jpg")
    assert np.allclose(ls.directions, [[0, 0, 1], [0.6, 0, 0.8]])
    assert ls.lu.tolist() == [0.0, 0.6] and ls.lv.tolist() == [0.0, 0.0]


def test_missing_final_newline_trailing_spaces_and_crlf():
    ls = ptm.parse_lp("2  \r\na.png 0 0 1   \r\nb.png -0.6 0 0.8")
    assert len(ls) == 2 and ls.paths[1] == "b.png"


def test_bare_xyz_list():
    ls = ptm.parse_lp("0 0 1\n0.6 0 0.8\n0 0.6 0.8\n")
    assert ls.paths is None and len(ls) == 3


def test_vectors_are_normalised():
    ls = ptm.parse_lp("1\na.png 0 0 2\n")
    assert ls.directions.tolist() == [[0.0, 0.0, 1.0]]


@pytest.mark.parametrize("text, line", [
    ("2\na.png 0,1 0,2 0,97\nb.png 0 0 1\n", 2),   # decimal commas
    ("1\na.png 0 0\n", 2),
    ("1\na.png 0 0 0\n", 2),                        # cannot be normalised
    ("3\na.png 0 0 1\nb.png 0 0 1\n", 1),           # count mismatch
    ("0 0 1\nb.png 0 0 1\n", 2),                    # mixed forms
])
def test_bad_lines_name_the_line(text, line):
    with pytest.raises(ptm.PtmError) as e:
        ptm.parse_lp(text, "x.lp")
    assert e.value.line == line and f"line {line}" in str(e.value)


def test_write_read_round_trip(tmp_path):
    ls = ptm.LightSet(np.array([[0.0, 0.0, 1.0], [0.6, 0.0, 0.8]]), ("a.png", "b.png"))
    ptm.write_lp(ls, tmp_path / "c.lp")
    back = ptm.read_lp(tmp_path / "c.lp")
    assert back.paths == ls.paths and np.allclose(back.directions, ls.directions, atol=1e-9)


def test_real_light_file_parses():
    from tests.helpers import require_real_capture

    ls = ptm.read_lp(require_real_capture())
    assert len(ls) == 240 and np.allclose(np.linalg.norm(ls.directions, axis=1), 1)


@settings(max_examples=examples(300), deadline=None)
@given(st.text(alphabet="0123456789.,-+eE \t\n\rabc/_", max_size=200))
def test_fuzz_lp_raises_only_ptmerror(text):
    try:
        ls = ptm.parse_lp(text)
    except ptm.PtmError:
        return
    assert np.all(np.isfinite(ls.directions)) and np.allclose(np.linalg.norm(ls.directions, axis=1), 1)
