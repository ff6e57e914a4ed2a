"""The app: the Hydra command, config loading, one run's session, the recorder lifecycle,
sweeps, signals and printing."""
