# @package _global_
# Paper Table I row 6: supervised on start-of-exposure labels, multi-stage losses (the paper's protocol for Tables I, II).
# At the paper's sample count on one GPU, at batch 256 (gpu_paper/recipe.yaml says what changes):
# python -m posenet_lab.train experiment=gpu_paper/table1_row6
defaults:
  - /experiment/paper/table1_row6
  - /experiment/gpu_paper/recipe

tags: [gpu_paper, table1_row6]
