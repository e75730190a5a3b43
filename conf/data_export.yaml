# python -m data_gen.export_planar root=DIR out=DIR2 format=posenet_planar
root: ???
out: ???
format: posenet_planar
overwrite: false
progress: true

hydra:
  run:
    dir: outputs/hydra/${hydra.job.name}/${now:%Y-%m-%d_%H-%M-%S}
  job:
    chdir: false
