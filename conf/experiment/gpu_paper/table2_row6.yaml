# @package _global_
# Paper Table II row 6: feature pyramid extractor (supervised, start labels).
# At the paper's sample count on one GPU, at batch 256 (gpu_paper/recipe.yaml says what changes):
# python -m posenet_lab.train experiment=gpu_paper/table2_row6
defaults:
  - /experiment/paper/table2_row6
  - /experiment/gpu_paper/recipe

tags: [gpu_paper, table2_row6]
