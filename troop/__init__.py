"""troop: the sampled-contour potential-field planner of Sanyal et al. (2012) for troops.

Rooms: `core` (plain numpy), `config` (the schema), `record` (output formats), `app` (the Hydra
command); `log_contract` and `atomic` are leaves that `pipelines` may use too. See
docs/architecture.md. Importing troop first pins numpy's kernels (`troop.kernels`).
"""

from troop.kernels import pin

pin()
