# What a run records: run.mcap (the source of truth) and run.rrd (for the Rerun viewer).
mcap: true
rrd: true
metrics: true         # the metrics stage at the end of the run (reads run.mcap)
costs:
  vehicles: first      # whose cost vectors are recorded: all | first | listed
  first: 8             # with vehicles=first: vehicles 0..7 (all of a small troop)
  listed: []           # with vehicles=listed: e.g. [0, 17, 512]
map_cells: 200         # obstacle map resolution (cells per side)
block_steps: 50        # the .rrd is sent in columns of this many steps
every: null            # the .rrd draws the vehicles every k-th step (null: ceil(vehicles / 1000))
viewer: none           # none | spawn (start a viewer) | connect (to viewer_url)
viewer_url: rerun+http://127.0.0.1:9876/proxy
