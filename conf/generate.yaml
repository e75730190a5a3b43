# python -m data_gen.generate data_gen=paper split=train num_pairs=N seed=S workers=K out=DIR
defaults:
  - data_gen: paper
  - textures: embedded
  - sensor: ideal       # the camera's sensor (conf/sensor/): ideal | mynteye_d1000 | random (drawn per pair)
  - world: null         # a floor, light and sensor together (conf/world/): default | arena
  - _self_

split: train          # train | val | test: picks the preset's split size and an independent random stream
num_pairs: null       # null: the preset's size for this split
seed: 0
workers: null         # worker processes; null: every core this process may use (its affinity)
chunk_size: 32        # pairs per storage chunk and per work unit (part of the data set's identity)
out: outputs/data/${data_gen.name}/${split}
overwrite: false      # replace an existing data set made with another config
renderer: cv2         # cv2 (warpPerspective) | torch (batched grid_sample)
device: cpu           # renderer=torch only: cpu | cuda
progress: true
# Debug, for tests of resumption only (not part of the data set's identity): once this run has written this many
# chunks, it SIGKILLs its workers and itself (a real, uncatchable kill: no cleanup, no summary); the same command
# without it then resumes. With workers=1 exactly that many chunks are written; with more, at least that many.
# null: never.
kill_after_chunks: null

hydra:
  run:
    dir: outputs/hydra/${hydra.job.name}/${now:%Y-%m-%d_%H-%M-%S}
  job:
    chdir: false
