# The embedded default: the generator's `quick` preset, 1,024 / 128 / 128 pairs (about 80 s to generate on 2 cores),
# generated on first use and cached.
_target_: posenet_lab.data.PairDataModule
root: ${paths.data_dir}/quick
format: native
generate: quick          # a data_gen preset: missing splits are generated into root first
target: mid              # supervised labels: start | mid (the paper's "*" rows)
batch_size: 16
num_workers: 0            # with cache=device the batches come from memory; a loader process would only compete
pin_memory: false
seed: 0
generate_workers: null   # generator processes (null: every core this process may use)
num_pairs: {train: 1024, val: 128, test: 128}  # {train: N, val: N, test: N}; null: the preset's split sizes
generate_overrides: null # {split: [generator settings]}; on the command line quoted:
                         # 'data.generate_overrides={train: ["data_gen.blur.adaptive=true"]}'
augment: null            # photometric augmentation on the training device: null | camera (posenet_lab.data.augment)
augment_settings: null   # e.g. {gamma: [0.8, 1.25], noise_std: 0.01}
skip_incomplete: false   # posenet_planar: leave out pairs missing a file (default: refuse the folder, naming it)
cache: device            # device: every split as uint8 tensors on the training device (the default data: 180 MB);
                         # none: loader workers read storage (data=paper, native, planar)
online: null             # {pairs_per_epoch, renderer, device, overrides}: render the training pairs on the fly (data=online)
