"""The self-supervised losses: the paper's form kept exactly, the coarse-to-fine pyramid, census, normalisation,
their settings' errors, and the landscape diagnostic."""

from __future__ import annotations

import pytest
import torch
from hydra.utils import instantiate
from omegaconf import OmegaConf

from posenet_lab.configs import compose
from posenet_lab.data import PairDataset
from posenet_lab.geometry import homo8_translation
from posenet_lab.losses import PhotometricLoss, TrainingBatch, photometric_loss
from posenet_lab.losses.photometric import census_distance, image_pyramid, soft_census, valid_pyramid
from posenet_lab.models import CascadeOutput
from posenet_lab.runs import loss_name


def pairs(root, count=4):
    data = PairDataset(root / "val")
    items = [data[i] for i in range(count)]
    return (torch.stack([s[k] for s in items]) for k in ("img1", "img2", "homo8"))


def warp(img2, homo8, t):
    from benchmarks.photometric_landscape import warp_with
    from posenet_lab.models.cascade_io import default_intrinsics

    K = default_intrinsics((224, 320), None).matrix(torch.float32)
    return warp_with(img2, homo8, t, K)


def test_the_paper_config_is_the_paper_loss_to_the_bit():
    loss = instantiate(compose("train", ["loss=photometric_paper"]).loss)
    assert loss.is_paper_form and loss_name(compose("train", ["loss=photometric_paper"]).loss) == "photometric_paper"
    torch.manual_seed(0)
    img1, img2 = torch.rand(2, 3, 1, 16, 24)
    valid = (torch.rand(3, 1, 16, 24) > 0.2).float()
    out = CascadeOutput(t_cam2=[torch.zeros(3, 3)] * 2, img2_warped=[img2, img2 * 0.9, img2 * 1.1],
                        valid=[valid] * 3)
    batch = TrainingBatch(img1, img2, torch.zeros(3, 8), torch.zeros(3, 8))
    stages = loss.stage_losses(batch, out)
    assert [s.item() for s in stages] == [photometric_loss(img1, w, valid).item() for w in (img2 * 0.9, img2 * 1.1)]


def test_every_paper_self_supervised_row_keeps_the_paper_loss():
    for row in range(1, 5):
        cfg = compose("train", [f"experiment=paper/table3_row{row}_selfsup"])
        assert loss_name(cfg.loss) == "photometric_paper", row
    assert loss_name(compose("train", ["experiment=gpu_paper/table3_row4_selfsup"]).loss) == "photometric_paper"


def test_runs_from_before_the_pyramid_read_as_the_paper_loss():
    old = OmegaConf.create({"_target_": "posenet_lab.losses.PhotometricLoss", "weights": "multistage", "alpha": 0.5,
                            "epsilon": 1e-9})
    assert loss_name(old) == "photometric_paper"
    assert loss_name(compose("train", []).loss) == "photometric"  # the default: coarse to fine


def test_pyramid_levels_halve_and_a_coarse_pixel_is_valid_only_where_all_its_pixels_are():
    levels = image_pyramid(torch.rand(2, 1, 32, 48), 4)
    assert [tuple(level.shape[-2:]) for level in levels] == [(32, 48), (16, 24), (8, 12), (4, 6)]
    valid = torch.ones(1, 1, 32, 48)
    valid[0, 0, 5, 7] = 0.0
    masks = valid_pyramid(valid, 4)
    assert masks[1][0, 0, 2, 3] == 0 and masks[1].sum() == 16 * 24 - 1
    assert masks[3][0, 0, 0, 0] == 0 and masks[3].sum() == 4 * 6 - 1
    gaussian = valid_pyramid(valid, 3, "gaussian")  # kornia's 5 x 5 kernels reach further
    assert gaussian[1].sum() < masks[1].sum()


@pytest.mark.parametrize("overrides", [[], ["loss.data_term=census"], ["loss.normalize=zero"],
                                       ["loss.pyramid=gaussian", "loss.levels=3"]])
def test_the_loss_is_lowest_at_the_truth_and_falls_towards_it_from_zero(tiny_data, overrides):
    """Census compares 7 x 7 neighbourhoods: it saturates a few pixels from the truth, so only its minimum is
    asserted; the Charbonnier forms fall all the way from zero."""
    loss = instantiate(compose("train", ["loss=photometric", *overrides]).loss)
    img1, img2, homo8 = pairs(tiny_data)
    t_true = homo8_translation(homo8)

    def value(t):
        return loss.pair_losses(img1, *warp(img2, homo8, t), per_pair=True)

    at_truth, half_way, at_zero = value(t_true), value(0.5 * t_true), value(0 * t_true)
    assert torch.all(at_truth < half_way) and torch.all(at_truth < at_zero)
    if "loss.data_term=census" not in overrides:
        assert torch.all(half_way < at_zero)
    for axis in range(3):
        for sign in (-1, 1):
            offset = torch.zeros(3)
            offset[axis] = sign * 0.02  # about 3 px at the image centre
            assert torch.all(at_truth < value(t_true + offset)), (axis, sign)


def test_normalised_loss_is_one_before_the_cascade_and_below_it_at_the_truth(tiny_data):
    loss = instantiate(compose("train", ["loss=photometric", "loss.normalize=zero"]).loss)
    img1, img2, homo8 = pairs(tiny_data)
    before = warp(img2, homo8, torch.zeros(4, 3))
    truth = warp(img2, homo8, homo8_translation(homo8))
    out = CascadeOutput(t_cam2=[torch.zeros(4, 3)] * 2, img2_warped=[before[0], before[0], truth[0]],
                        valid=[before[1], before[1], truth[1]])
    first, second = loss.stage_losses(TrainingBatch(img1, img2, homo8, homo8), out)
    assert first.item() == pytest.approx(1.0, abs=1e-6) and second.item() < 0.5


def test_census_is_zero_for_the_same_image_and_blind_to_brightness():
    image = torch.rand(1, 1, 12, 16)
    census = soft_census(image, 5)
    assert census.shape == (1, 25, 12, 16)
    assert census_distance(census, census).abs().max() == 0
    brighter = soft_census((image * 0.8 + 0.1), 5)
    flipped = soft_census(image.flip(-1), 5)
    assert census_distance(census, brighter).mean() < 0.05 < census_distance(census, flipped).mean()


@pytest.mark.parametrize("setting, message", [
    ("loss.levels=0", "loss.levels=0 must be between 1"),
    ("loss.level_weights=[1,1]", r"loss.level_weights=\[1.0, 1.0\] must give 5"),
    ("loss.data_term=ssd", "loss.data_term='ssd' is unknown"),
    ("loss.normalize=batch", "loss.normalize='batch' is unknown"),
    ("loss.pyramid=laplace", "loss.pyramid='laplace' is unknown"),
    ("loss.census_patch=4", "loss.census_patch=4 must be an odd number"),
    ("loss.fine_warmup_pairs=-1", "loss.fine_warmup_pairs=-1 must be 0"),
])
def test_bad_settings_name_themselves_before_any_work(tmp_path, setting, message):
    from posenet_lab.configs import ConfigError
    from posenet_lab.train import train

    from ..helpers import make_cfg, short

    with pytest.raises(ValueError, match=message):
        PhotometricLoss(**{k: v for k, v in compose("train", ["loss=photometric", setting]).loss.items()
                           if k != "_target_"})
    with pytest.raises(ConfigError, match=message):
        train(make_cfg(tmp_path, tmp_path / "never", "loss=photometric", setting, *short()))
    assert not (tmp_path / "never").exists()


def _warp_batch(tiny_data, count=4):
    """A batch of validation pairs and a one-block output whose warp is image 2 moved half-way to the truth."""
    img1, img2, homo8 = pairs(tiny_data, count)
    t_true = homo8_translation(homo8)
    before, valid_before = warp(img2, homo8, torch.zeros_like(t_true))
    half, valid_half = warp(img2, homo8, 0.5 * t_true)
    batch = TrainingBatch(img1, img2, homo8, homo8)
    return batch, CascadeOutput(img2_warped=[before, half], valid=[valid_before, valid_half])


def test_the_coarse_to_fine_curriculum_starts_on_the_coarsest_level_and_ends_on_all(tiny_data):
    batch, out = _warp_batch(tiny_data)
    curriculum = PhotometricLoss(levels=4, fine_warmup_pairs=1000)
    assert curriculum.follows_progress and not PhotometricLoss(levels=4).follows_progress
    curriculum.set_progress(0)
    coarsest = PhotometricLoss(levels=4, level_weights=[0, 0, 0, 1])
    assert torch.allclose(curriculum(batch, out).total, coarsest(batch, out).total)
    curriculum.set_progress(1000)
    assert torch.allclose(curriculum(batch, out).total, PhotometricLoss(levels=4)(batch, out).total)
    curriculum.set_progress(500)  # the 1/4 level fully in, the 1/2 level half, full resolution not yet
    assert curriculum.step_level_weights == pytest.approx([0.0, 0.5, 1.0, 1.0])


def test_the_ssim_warm_up_starts_on_the_l1_error_and_ends_on_monodepth2s_mix(tiny_data):
    from posenet_lab.losses.photometric_ssim import PhotometricSSIMLoss

    batch, out = _warp_batch(tiny_data)
    warming = PhotometricSSIMLoss(ssim_warmup_pairs=2048)
    warming.set_progress(0)
    assert torch.allclose(warming(batch, out).total, PhotometricSSIMLoss(alpha_ssim=0.0)(batch, out).total)
    warming.set_progress(4096)
    assert torch.allclose(warming(batch, out).total, PhotometricSSIMLoss()(batch, out).total)
    with pytest.raises(ValueError, match="loss.ssim_warmup_pairs=-5 must be 0"):
        PhotometricSSIMLoss(ssim_warmup_pairs=-5)


def test_training_tells_a_curriculum_the_pairs_of_every_step(tiny_data, tmp_path, monkeypatch):
    from posenet_lab.train import train

    from ..helpers import make_cfg, short

    told = []
    original = PhotometricLoss.set_progress
    monkeypatch.setattr(PhotometricLoss, "set_progress",
                        lambda self, pairs: (told.append(pairs), original(self, pairs)))
    train(make_cfg(tmp_path, tiny_data, "loss=photometric", "loss.fine_warmup_pairs=4", "test=false",
                   "export=false", *short("trainer.limit_train_batches=3")))
    assert told == [0, 2, 4]  # batches of 2 pairs: the pairs of the steps taken before each step


def test_the_landscape_diagnostic_finds_the_truth_and_a_descent_towards_it(tiny_data, tmp_path):
    from benchmarks import photometric_landscape

    summaries = photometric_landscape.main(["--data", str(tiny_data / "val"), "--pairs", "8", "--batch", "8",
                                            "--json", str(tmp_path / "l.json"), "--plot", str(tmp_path / "l.png")])
    for name in ("photometric_paper", "photometric"):
        every = summaries[name]["all"]
        assert every["pairs"] == 8 and every["ray_minimum_at_truth"] >= 7 / 8
        assert every["descent_cosine_at_zero"] > 0.3 and every["not_at_truth"] <= 1 / 8
    # the coarse levels make the loss fall as steeply at zero as near the truth, or more so than the paper's
    assert summaries["photometric"]["all"]["slope_ratio"] > summaries["photometric_paper"]["all"]["slope_ratio"]
    assert (tmp_path / "l.png").stat().st_size > 1000 and (tmp_path / "l.json").exists()


# ---------------------------------------------------------------------------------------------------------------
# The README's self-supervised commands, exactly as printed (minutes each on 2 cores: slow)

def _run(command: str, timeout_s: int) -> str:
    import shlex
    import subprocess
    import sys
    from pathlib import Path

    argv = shlex.split(command)
    assert argv[0] == "python"
    repo = Path(__file__).resolve().parents[2]
    out = subprocess.run([sys.executable, *argv[1:]], cwd=repo, capture_output=True, text=True, timeout=timeout_s)
    assert out.returncode == 0, out.stderr[-3000:]
    return out.stdout + out.stderr


@pytest.mark.slow
def test_the_design_card_command_learns_without_labels():
    import json
    import re
    from pathlib import Path

    log = _run("python -m posenet_lab.train model=pyramid4 loss=photometric", 3600)
    run_dir = Path(re.findall(r"RUN_DIR (\S+)", log)[-1])
    metrics = json.loads((run_dir / "metrics.json").read_text())["metrics"]
    assert metrics["val/epe"] < 0.6 * metrics["val/zero_epe"] and metrics["test/epe"] < metrics["test/zero_epe"]


@pytest.mark.slow
def test_the_landscape_command_runs_as_printed():
    log = _run("python -m benchmarks.photometric_landscape", 1800)
    assert "== loss photometric_paper" in log and "== loss photometric " in log


def test_the_shipped_self_supervised_network_predicts_held_out_pairs(tmp_path, tiny_data):
    from posenet_lab import runs
    from posenet_lab.geometry import without_prior

    net, _ = runs.load_network(runs.materialise_pretrained("cpu_selfsup", into=tmp_path))
    assert net.name == "table2_row6"  # experiment=cpu_fast_selfsup
    data = PairDataset(tiny_data / "test")  # the quick preset's test stream: pairs its training never read
    items = [data[i] for i in range(len(data))]
    img1, img2, homo8 = (torch.stack([s[k] for s in items]) for k in ("img1", "img2", "homo8"))
    with torch.no_grad():
        t = net(img1, img2, without_prior(homo8))
    t_true = homo8_translation(homo8)
    rmse, zero = ((t - t_true).square().mean(0).sqrt().mean()), t_true.square().mean(0).sqrt().mean()
    assert rmse < 0.5 * zero
    assert loss_name(OmegaConf.load(runs.PRETRAINED_DIR / "cpu_selfsup" / "config.yaml").loss) == "photometric"


@pytest.mark.parametrize("out_of_view, expected", [("ignore", 0.0), ("before", None)])
def test_a_warp_with_nothing_in_view_scores_zero_only_where_out_of_view_pixels_are_ignored(out_of_view, expected):
    """The paper's masked mean has a degenerate minimum: a translation that pushes image 2 out of view scores 0.
    With ``out_of_view=before`` those pixels keep their error from before the cascade instead."""
    loss = instantiate(compose("train", ["loss=photometric", f"loss.out_of_view={out_of_view}"]).loss)
    torch.manual_seed(0)
    img1, img2 = torch.rand(2, 2, 1, 32, 48)
    inside, outside = torch.ones(2, 1, 32, 48), torch.zeros(2, 1, 32, 48)
    out = CascadeOutput(t_cam2=[torch.zeros(2, 3)], img2_warped=[img2, torch.zeros_like(img2)], valid=[inside, outside])
    (stage,) = loss.stage_losses(TrainingBatch(img1, img2, torch.zeros(2, 8), torch.zeros(2, 8)), out)
    before = loss.pair_losses(img1, img2, inside)
    assert stage.item() == pytest.approx(before.item() if expected is None else expected, rel=1e-6)
    assert before.item() > 0.1
