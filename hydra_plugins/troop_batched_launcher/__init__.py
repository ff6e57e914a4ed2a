"""troop's Hydra launcher `batched` (troop.app.batched): a sweep's seeds as one simulation."""
