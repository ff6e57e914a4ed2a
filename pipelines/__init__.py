"""Post-processing stages: they read run logs (run.mcap is the source of truth), not the sim.

`troop.kernels` is imported before anything else, numpy first of all, so that a stage's numbers
take the bits of an AVX2 machine's numpy on any x86-64 CPU with AVX2, as the runs' do.
"""

import troop.kernels  # noqa: F401
