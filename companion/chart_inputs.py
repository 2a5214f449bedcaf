"""The chart's inputs as one record: the GeoJSON file's content and the autopilot's geofence (issue 16).

``companion run`` builds its one chart from ``autonomy.chart_file`` and the geofence it downloads
(companion/chart.py). It writes those inputs -- the file's text as it was read, the fence as parsed -- into the
decision log as a ``chart`` record each time it builds the chart, so that ``companion replay`` rebuilds the
very same chart at the same instant, even when the file on disk has since changed. Pure: text and values in,
a chart out; reading the file is the caller's.
"""

from __future__ import annotations

import hashlib
import json
from typing import Any

from companion.chart import Chart, ChartError, chart_from_fence, chart_from_geojson
from companion.geo import GeoOrigin
from companion.state import Fence, FenceCircle, FencePolygon


def fence_to_dict(fence: Fence | None) -> dict | None:
    if fence is None:
        return None
    return {"polygons": [{"inclusion": p.inclusion, "vertices_deg": [list(v) for v in p.vertices_deg]}
                         for p in fence.polygons],
            "circles": [{"inclusion": c.inclusion, "center_deg": list(c.center_deg), "radius_m": c.radius_m}
                        for c in fence.circles]}


def fence_from_dict(d: dict | None) -> Fence | None:
    if d is None:
        return None
    return Fence(tuple(FencePolygon(bool(p["inclusion"]), tuple((float(a), float(b)) for a, b in p["vertices_deg"]))
                       for p in d.get("polygons", ())),
                 tuple(FenceCircle(bool(c["inclusion"]), (float(c["center_deg"][0]), float(c["center_deg"][1])),
                                   float(c["radius_m"])) for c in d.get("circles", ())))


def chart_record(file: str | None, geojson_text: str | None, fence: Fence | None, origin: GeoOrigin) -> dict:
    """The decision log's ``chart`` record fields: what the chart is built from, and in which NED origin."""
    return {"file": file, "geojson": geojson_text,
            "sha256": hashlib.sha256(geojson_text.encode()).hexdigest() if geojson_text is not None else None,
            "fence": fence_to_dict(fence), "origin": [origin.lat_deg, origin.lon_deg, origin.alt_m]}


def build_chart(file: str | None, geojson_text: str | None, fence: Fence | None, origin: GeoOrigin) -> Chart | None:
    """The one chart from the GeoJSON text (of ``file``, named in errors) and the geofence, in ``origin``;
    None when neither has anything. Raises ChartError (naming the file) on a bad input."""
    chart = None
    if geojson_text is not None:
        try:
            data: Any = json.loads(geojson_text)
        except json.JSONDecodeError as exc:
            raise ChartError(f"{file}: invalid JSON: {exc}") from exc
        chart = chart_from_geojson(data, origin, source=str(file))
    if fence is not None and not fence.empty:
        fence_chart = chart_from_fence(fence, origin)
        chart = fence_chart if chart is None else chart.merged(fence_chart)
    return chart


def chart_of_record(r: dict, origin: GeoOrigin | None = None) -> Chart | None:
    """The chart a ``chart`` record describes, in ``origin`` (default: the record's own)."""
    if origin is None:
        origin = GeoOrigin(*r["origin"])
    return build_chart(r.get("file"), r.get("geojson"), fence_from_dict(r.get("fence")), origin)
