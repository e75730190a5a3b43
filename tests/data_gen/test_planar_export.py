"""PoseNet_Planar folders: the command line's generate, export, import and inspect end to end, the published
fixture pairs, an export over an earlier one, pairs missing a file or of another size."""

import json
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from posenet_lab.data.formats import NativePairs
from data_gen.generate import generate
from data_gen.statistics import dataset_statistics
from posenet_lab.configs import compose as compose_config
from posenet_lab.geometry import Intrinsics

from .helpers import read_all, run_module


def test_command_line_generate_export_import_inspect(tmp_path):
    """The README's commands end to end: generate, export to PoseNet_Planar folders, import, inspect."""
    native = tmp_path / "native"
    out = run_module(
        "data_gen.generate", "data_gen=quick", "split=train", "num_pairs=6", "seed=5", "workers=2",
        f"out={native}", "chunk_size=4", f"hydra.run.dir={tmp_path / 'hydra'}",
    )
    assert "6 pairs" in out.stdout
    planar = tmp_path / "planar"
    run_module("data_gen.export_planar", f"root={native}", f"out={planar}", "format=posenet_planar", "progress=false",
               f"hydra.run.dir={tmp_path / 'hydra'}")
    files = sorted(p.name for p in (planar / "train" / "quick").iterdir())
    assert len(files) == 18 and files[0].endswith("-absolutePose.txt")
    reimported = tmp_path / "reimported"
    run_module("data_gen.import_planar", f"root={planar}", f"out={reimported}", "progress=false",
               f"hydra.run.dir={tmp_path / 'hydra'}")
    a, b = read_all(native), read_all(reimported)
    np.testing.assert_array_equal(a["img1"], b["img1"])
    np.testing.assert_allclose(a["poses"], b["poses"], atol=1e-8)
    for root, fmt in ((native, "native"), (planar, "posenet_planar")):
        run_module("data_gen.inspect", f"root={root}", f"format={fmt}", f"hydra.run.dir={tmp_path / 'hydra'}")
        stats = json.loads((Path(root) / "stats.json").read_text())
        assert stats["num_pairs"] == 6 and len(stats["mean_flow_px"]) == 2 and len(stats["max_flow_px"]) == 2
        assert stats["photometric_error_gt"] < stats["photometric_error_derotated"] / 5
        assert (Path(root) / "preview.png").stat().st_size > 0


def test_import_of_published_fixture_pairs(planar_fixture_root, tmp_path):
    from data_gen.import_planar import import_planar

    cfg = compose_config("data_import", [f"root={planar_fixture_root}", f"out={tmp_path / 'n'}", "progress=false"])
    import_planar(cfg)
    pairs = NativePairs(tmp_path / "n")
    assert len(pairs) == 3
    stats = dataset_statistics(pairs, Intrinsics())
    assert stats["photometric_error_derotated"] > 10 * stats["photometric_error_gt"]


def test_export_overwrite_replaces_the_earlier_export_and_keeps_other_files(generate_cfg, tmp_path):
    """Exporting 4 pairs over a 12-pair export leaves 4 pairs (not 16); a file the exporter did not write stays,
    and without overwrite=true the earlier export is left as it was."""
    from posenet_lab.data import planar
    from data_gen.export_planar import export

    big, small = generate_cfg("num_pairs=12", out=tmp_path / "big"), generate_cfg("num_pairs=4", out=tmp_path / "small")
    generate(big)
    generate(small)
    out = tmp_path / "planar"

    def export_cfg(root, overwrite):
        return compose_config("data_export", [f"root={root}", f"out={out}", f"overwrite={overwrite}", "progress=false"])

    folder = export(export_cfg(big.out, False))
    (folder / "notes.txt").write_text("mine")
    before = sorted(p.name for p in folder.iterdir())
    with pytest.raises(FileExistsError, match="pass overwrite=true"):
        export(export_cfg(small.out, False))
    assert sorted(p.name for p in folder.iterdir()) == before
    export(export_cfg(small.out, True))
    assert len(planar.find_pairs(out)) == 4 and len(planar.pair_files(folder)) == 12
    assert (folder / "notes.txt").read_text() == "mine"
    assert not any(p.name.endswith(".partial") for p in folder.parent.iterdir())


def test_a_planar_pair_missing_a_file_is_named_unless_skipped(generate_cfg, tmp_path):
    """import_planar, inspect and evaluate refuse a PoseNet_Planar folder with a pair missing an image, naming
    it; with skip_incomplete=true they leave that pair out (issue 13 item 5)."""
    from posenet_lab.data import planar
    from posenet_lab.data.formats import open_pairs
    from data_gen.export_planar import export
    from data_gen.import_planar import import_planar
    from posenet_lab.data import PairDataset

    cfg = generate_cfg("num_pairs=6")
    generate(cfg)
    folder = export(compose_config("data_export", [f"root={cfg.out}", f"out={tmp_path / 'planar'}",
                                                   "progress=false"]))
    victim = sorted(folder.glob("*-img_2.png"))[2]
    victim.unlink()
    message = f"1 incomplete PoseNet_Planar pair.*{victim.name}.*skip_incomplete=true"
    with pytest.raises(ValueError, match=message):
        open_pairs(tmp_path / "planar", "posenet_planar")
    with pytest.raises(ValueError, match=message):
        PairDataset(tmp_path / "planar", "posenet_planar")
    imported = tmp_path / "imported"
    with pytest.raises(ValueError, match=message):
        import_planar(compose_config("data_import", [f"root={tmp_path / 'planar'}", f"out={imported}",
                                                     "progress=false"]))
    assert not imported.exists()
    assert len(open_pairs(tmp_path / "planar", "posenet_planar", skip_incomplete=True)) == 5
    assert len(PairDataset(tmp_path / "planar", "posenet_planar", skip_incomplete=True)) == 5
    assert len(planar.find_pairs(tmp_path / "planar", skip_incomplete=True)) == 5


def test_a_planar_pair_of_another_size_is_named(generate_cfg, tmp_path):
    from posenet_lab.data.formats import open_pairs
    from data_gen.export_planar import export
    from posenet_lab.data import PairDataset

    cfg = generate_cfg("num_pairs=4")
    generate(cfg)
    folder = export(compose_config("data_export", [f"root={cfg.out}", f"out={tmp_path / 'planar'}", "progress=false"]))
    small = sorted(folder.glob("*-img_1.png"))[2]
    for k in (1, 2):
        path = Path(str(small).replace("-img_1.png", f"-img_{k}.png"))
        Image.fromarray(np.asarray(Image.open(path))[:112, :160]).save(path)
    pairs = open_pairs(tmp_path / "planar", "posenet_planar")
    name = small.name[: -len("-img_1.png")]
    with pytest.raises(ValueError, match=f"{name}.* are 112x160 but the first pair .* is 224x320"):
        pairs.batch(0, 4)
    dataset = PairDataset(tmp_path / "planar", "posenet_planar")
    with pytest.raises(ValueError, match="are 112x160 but the first pair"):
        dataset[2]
