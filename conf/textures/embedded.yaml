# No download: scikit-image's photographs (randomly turned, mirrored, gamma-changed) and procedural textures.
kind: embedded
photo_fraction: 0.5
procedural_kinds: [dead_leaves, fractal_noise, shapes, gratings]
