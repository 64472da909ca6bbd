"""Arrays written as .npz by name (granflow.io.save_npz) read back as they were."""

from __future__ import annotations

import io

import numpy as np
import pytest

from granflow.inputs import npz_arrays
from granflow.io import save_npz


@pytest.mark.parametrize("compress", [True, False])
def test_arrays_come_back_under_their_names(compress: bool) -> None:
    arrays = {"pos": np.array([1 + 2j, 3 - 4j]), "ids": np.arange(3), "name": np.array("fig1")}
    buffer = io.BytesIO()
    save_npz(buffer, arrays, compress=compress)
    buffer.seek(0)
    back = npz_arrays(buffer)
    assert list(back) == list(arrays)
    for name, value in arrays.items():
        assert back[name].dtype == value.dtype and np.array_equal(back[name], value)


def test_an_array_named_as_numpy_s_keyword_is_refused() -> None:
    with pytest.raises(ValueError, match="'allow_pickle'"):
        save_npz(io.BytesIO(), {"allow_pickle": np.zeros(2)})
