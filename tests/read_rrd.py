"""Reads a siloflow .rrd back with the Python rerun-sdk (0.36.3) and prints what it holds as JSON:
entities with their row counts, timelines, the number of points in the last particle frame,
and the smallest view y of the particles (y is logged negated: the top of the pile is most negative)."""
import json
import sys

from rerun.experimental import RrdReader

reader = RrdReader(sys.argv[1])
rows, timelines = {}, set()
last_points, last_t, min_y = 0, None, None
for chunk in reader.stream():
    path = chunk.entity_path
    rows[path] = rows.get(path, 0) + chunk.num_rows
    timelines.update(chunk.timeline_names)
    if path == "/silo/particles":
        rb = chunk.to_record_batch()
        pos = rb.column("Points2D:positions")
        t = rb.column("sim_time") if "sim_time" in rb.schema.names else None
        for i in range(rb.num_rows):
            ti = t[i].value if t is not None else None
            if last_t is None or (ti is not None and ti >= last_t):
                last_t = ti
                pts = pos[i].values.to_pylist() if pos[i].is_valid else []
                last_points = len(pts)
                if pts:
                    min_y = min(p[1] for p in pts)
print(json.dumps({
    "entities": rows,
    "timelines": sorted(timelines),
    "last_points": last_points,
    "last_min_view_y": min_y,
    "blueprints": len(reader.blueprints()),
}))
