# @package _global_
# Paper Table II row 4, bilinear downsampling (supervised, start labels).
# At the paper's sample count on one GPU, at batch 256 (gpu_paper/recipe.yaml says what changes):
# python -m posenet_lab.train experiment=gpu_paper/table2_row4
defaults:
  - /experiment/paper/table2_row4
  - /experiment/gpu_paper/recipe

tags: [gpu_paper, table2_row4]
