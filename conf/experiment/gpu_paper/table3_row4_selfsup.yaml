# @package _global_
# Paper Table III row 4 (Table II 4(i)*), self-supervised.
# At the paper's sample count on one GPU, at batch 256 (gpu_paper/recipe.yaml says what changes):
# python -m posenet_lab.train experiment=gpu_paper/table3_row4_selfsup
defaults:
  - /experiment/paper/table3_row4_selfsup
  - /experiment/gpu_paper/recipe

tags: [gpu_paper, table3_row4_selfsup]
