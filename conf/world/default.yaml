# @package _global_
# The default world: the embedded rich textures, seen by the ideal sensor (every paper row's data). The same as no
# world=; named so that a sweep can list it beside the others (world=default,arena).
defaults:
  - override /textures: embedded
  - override /sensor: ideal
