"""Reads the default layout (blueprint) of a siloflow .rrd back with the Python rerun-sdk
(0.36.3) and prints it as JSON: the views' names and classes, the visual bounds set on views,
the panels' states and the time panel's play state; plus the row count of each entity of the
recording."""
import json
import sys

from rerun.experimental import RrdReader


def values(rb, col):
    """The flattened values of a column, or [] if the batch has none."""
    if col not in rb.schema.names:
        return []
    out = []
    for cell in rb.column(col).to_pylist():
        if cell is None:
            continue
        out.extend(cell if isinstance(cell, list) else [cell])
    return out


reader = RrdReader(sys.argv[1])
rows = {}
for chunk in reader.stream():
    rows[chunk.entity_path] = rows.get(chunk.entity_path, 0) + chunk.num_rows
views, bounds, panels = {}, {}, {}
for chunk in reader.stream(store=reader.blueprints()[0]):
    path, rb = str(chunk.entity_path), chunk.to_record_batch()
    if path.startswith("/view/") and path.count("/") == 2:
        vid = path.split("/")[2]
        names = values(rb, "ViewBlueprint:display_name")
        classes = values(rb, "ViewBlueprint:class_identifier")
        views[vid] = {"name": names[0] if names else None, "class": classes[0] if classes else None}
    elif path.endswith("/VisualBounds2D"):
        r = values(rb, "VisualBounds2D:range")
        bounds[path.split("/")[2]] = r[0] if r else None
    elif path.endswith("_panel"):
        panels[path.strip("/")] = {
            c.split(":")[1]: values(rb, c) for c in rb.schema.names if ":" in c
        }
for vid, b in bounds.items():
    views.setdefault(vid, {})["bounds"] = b
print(json.dumps({"entities": rows, "views": list(views.values()), "panels": panels}, default=str))
