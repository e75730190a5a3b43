# Self-supervised SSIM + L1 (Monodepth2: Godard et al. ICCV 2019), via kornia.losses.ssim_loss, over valid pixels.
_target_: posenet_lab.losses.photometric_ssim.PhotometricSSIMLoss
alpha_ssim: 0.85      # SSIM's share of the per-pixel error; the rest is L1
window_size: 3
weights: multistage
ssim_warmup_pairs: 0  # the SSIM share ramps from 0 (L1 alone) to alpha_ssim over this many training pairs
