# python -m data_gen.import_planar root=DIR2 out=DIR3
root: ???
out: ???
chunk_size: 32
overwrite: false
progress: true
skip_incomplete: false    # leave out pairs missing a file (default: refuse the folder, naming the first)
intrinsics: {fx: 159.5, fy: 159.5, cx: 159.5, cy: 111.5, width: 320, height: 224}

hydra:
  run:
    dir: outputs/hydra/${hydra.job.name}/${now:%Y-%m-%d_%H-%M-%S}
  job:
    chdir: false
