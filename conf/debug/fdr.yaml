# @package _global_
# One training and one validation batch: a smoke test of the whole loop.
trainer:
  fast_dev_run: true
test: false
export: false
