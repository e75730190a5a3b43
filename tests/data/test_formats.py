"""The data set formats: one reader per format in DATA_FORMATS, the names derived from it."""

from __future__ import annotations

import numpy as np
import pytest

from data_gen.generate import generate
from posenet_lab.configs import compose
from posenet_lab.data.formats import DATA_FORMATS, FORMATS, NativePairs, PlanarPairs, open_pairs
from posenet_lab.registry import UnknownEntryError


def test_formats_are_derived_from_the_registry():
    assert DATA_FORMATS.available() == ["native", "posenet_planar"]
    assert FORMATS == ("native", "posenet_planar") and tuple(FORMATS) == tuple(DATA_FORMATS.available())
    assert "native" in FORMATS and "hdf5" not in FORMATS
    assert f"{FORMATS}" == "('native', 'posenet_planar')"
    assert DATA_FORMATS.get("native") is NativePairs and DATA_FORMATS.get("posenet_planar") is PlanarPairs


def test_a_format_registered_later_is_listed_and_opened(tmp_path):
    @DATA_FORMATS.register("empty")
    class EmptyPairs:
        chunk_size = 1

        def __init__(self, root):
            self.root = root

        def __len__(self) -> int:
            return 0

    try:
        assert "empty" in FORMATS and FORMATS[-1] == "empty"
        assert len(open_pairs(tmp_path, "empty")) == 0
    finally:
        DATA_FORMATS.remove("empty")
    assert "empty" not in FORMATS


def test_unknown_format_names_the_setting_and_the_formats(tmp_path):
    with pytest.raises(UnknownEntryError, match=r"data\.format='hdf5' is unknown; expected one of "
                                                r"\['native', 'posenet_planar'\]"):
        open_pairs(tmp_path, "hdf5")
    with pytest.raises(ValueError, match=r"format='hdf5' is unknown"):  # another command's setting
        open_pairs(tmp_path, "hdf5", where="format")


def test_both_readers_give_the_same_pairs(tmp_path):
    from data_gen.export_planar import export

    native = tmp_path / "native"
    generate(compose("generate", [f"out={native}", "progress=false", "workers=1", "chunk_size=2", "num_pairs=3",
                                  "data_gen=quick"]))
    export(compose("data_export", [f"root={native}", f"out={tmp_path / 'planar'}", "format=posenet_planar",
                                   "progress=false"]))
    a, b = open_pairs(native, "native"), open_pairs(tmp_path / "planar", "posenet_planar")
    assert len(a) == len(b) == 3 and (a.chunk_size, b.chunk_size) == (2, 1)
    for i in range(3):
        np.testing.assert_array_equal(a.pair(i)[0], b.pair(i)[0])
        np.testing.assert_allclose(a.pair(i)[2], b.pair(i)[2], atol=1e-8)
    # What each pair shows: the generator's texture names in the native set; the published folders do not say.
    assert a.sources() == [str(t) for t in a.group["texture"][:]] and len(a.sources()) == 3
    assert all(s.startswith(("procedural:", "skimage:")) for s in a.sources())
    assert b.sources() is None
