# python -m data_gen.inspect root=DIR [format=posenet_planar]
root: ???
format: native            # native | posenet_planar
out: null                 # where stats.json and preview.png go; null: root
max_pairs: null           # null: every pair
batch_size: 64
skip_incomplete: false    # posenet_planar: leave out pairs missing a file (default: refuse, naming the first)
preview_pairs: 4
intrinsics: {fx: 159.5, fy: 159.5, cx: 159.5, cy: 111.5, width: 320, height: 224}   # posenet_planar only

hydra:
  run:
    dir: outputs/hydra/${hydra.job.name}/${now:%Y-%m-%d_%H-%M-%S}
  job:
    chdir: false
