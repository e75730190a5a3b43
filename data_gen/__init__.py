"""data_gen: synthetic image pairs of a camera moving fast above textured planes, with motion blur."""
