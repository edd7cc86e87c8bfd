#!/usr/bin/env python3
"""Writes the fixed images and golden metric values that tests/apps/metrics_test.cpp checks.

Run once by hand (needs `pip install scikit-image flip-evaluator`); CI only reads the output:
  metric_images.f32   -- float32 little-endian, images one after another, each planar RGB
                         (3 x H x W), values on the 8-bit grid k/255
  metric_goldens.json -- sizes, image names, and per test image: PSNR (range 1), SSIM
                         (skimage defaults, data_range 1 and 2), mean FLIP (LDR, 67 ppd)
                         and the FLIP map at a few pixels
"""
import json
import os

import flip_evaluator as flip
import numpy as np
from skimage.metrics import peak_signal_noise_ratio, structural_similarity
from scipy.ndimage import gaussian_filter

H, W = 40, 56
HERE = os.path.dirname(os.path.abspath(__file__))
rng = np.random.default_rng(20221207)


def q8(img):
    # Exactly representable in the float32 file, so both sides see the same values.
    return (np.round(np.clip(img, 0, 1) * 255) / 255).astype(np.float32).astype(np.float64)


yy, xx = np.mgrid[0:H, 0:W].astype(np.float64)
ref = np.stack([0.5 + 0.4 * np.sin(xx / 5.0), yy / H, 0.5 + 0.4 * np.cos((xx + yy) / 7.0)], axis=-1)
ref[10:22, 8:30] = [0.9, 0.2, 0.1]                       # a flat red box: edges for FLIP
ref[(xx - 40) ** 2 + (yy - 25) ** 2 < 64] = [0.1, 0.8, 0.3]
ref = q8(ref)
tests = {
    "noisy": q8(ref + rng.normal(0, 0.08, ref.shape)),
    "blurred": q8(np.stack([gaussian_filter(ref[..., c], 1.5) for c in range(3)], axis=-1)),
    "shifted": q8(ref * np.array([0.8, 1.0, 1.15]) + 0.05),
    "salt": q8(np.where(rng.random(ref.shape[:2] + (1,)) < 0.03, 1.0, ref)),
}

images = [ref] + list(tests.values())
with open(os.path.join(HERE, "metric_images.f32"), "wb") as f:
    for img in images:
        f.write(np.ascontiguousarray(img.transpose(2, 0, 1)).astype("<f4").tobytes())

probe = [(0, 0), (15, 9), (20, 30), (25, 40), (39, 55)]  # (row, col)
goldens = {"width": W, "height": H, "images": ["reference"] + list(tests), "probe_pixels": probe, "tests": {}}
ref32 = ref.astype(np.float32)
for name, img in tests.items():
    fmap, fmean, _ = flip.evaluate(ref32, img.astype(np.float32), "LDR", applyMagma=False,
                                   parameters={"ppd": 67.0})
    fmap = np.asarray(fmap).reshape(H, W)
    goldens["tests"][name] = {
        "psnr": float(peak_signal_noise_ratio(ref, img, data_range=1)),
        "ssim": float(structural_similarity(ref, img, channel_axis=-1, data_range=1)),
        "ssim_range2": float(structural_similarity(ref, img, channel_axis=-1, data_range=2)),
        "flip": float(fmean),
        "flip_probe": [float(fmap[r, c]) for r, c in probe],
    }
with open(os.path.join(HERE, "metric_goldens.json"), "w") as f:
    json.dump(goldens, f, indent=1)
print(json.dumps(goldens["tests"], indent=1))
