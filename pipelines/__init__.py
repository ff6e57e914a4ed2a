"""Post-processing stages: they read run logs (run.mcap is the source of truth), not the sim."""
