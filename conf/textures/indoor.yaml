# Texture-poor indoor floors (data_gen/textures/indoor.py): concrete, foam mats, repetitive tiles, with sparse tape
# markings. No download.
kind: indoor
floors: [concrete, mats, tiles]
contrast: 0.5            # amplitude of every floor pattern (1: the strongest; 0.1: barely visible)
markings_per_mpx: 40.0   # tape markings per million texture pixels (100 m² of floor at 100 px per metre)
