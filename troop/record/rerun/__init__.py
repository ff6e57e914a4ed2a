"""`run.rrd`: the Rerun recording (rerun-sdk 0.41), with its blueprint and viewer sinks."""
