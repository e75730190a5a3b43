# Several nodes under SLURM: pair with hydra/launcher=submitit_slurm (hydra.launcher.nodes and tasks_per_node
# must match num_nodes and devices); Lightning reads the ranks from SLURM's environment.
defaults:
  - ddp

accelerator: gpu
devices: 4
num_nodes: 2
