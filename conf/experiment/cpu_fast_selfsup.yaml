# @package _global_
# cpu_fast without labels: its data, network, schedule, weight average and budget (6 epochs), trained with the
# coarse-to-fine photometric loss. The supervised target of cpu_fast (val EPE 0.0177) stays its stopping point,
# so the two are compared at the same budget: `experiment=cpu_fast` against `experiment=cpu_fast_selfsup`.
defaults:
  - cpu_fast
  - override /loss: photometric

tags: [cpu_fast, selfsup]
# The loss its figures and pretrained/cpu_selfsup were measured with: 4 levels, no curriculum (the default loss's
# 5 levels and curriculum are not measured at this budget yet).
loss:
  levels: 4
  fine_warmup_pairs: 0
