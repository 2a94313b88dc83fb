"""The cam's drawing, ``cam.dxf``.

**The drawing** (:func:`drawing`): ``cam.dxf``, DXF R2010 through ezdxf, millimetres (``$INSUNITS`` = 4), on
named layers (:data:`LAYERS`): the closed outline as one LWPOLYLINE (the lobes' points as vertices; each fillet
and dwell arc an exact arc, the bulge of the vertex it starts at: :func:`polyline`), the pitch curves (the roller
centre's path over each lobe), the base circle, the shaft's centre mark, each follower's roller at q = 0 and its
line of travel (the roller centre's radial travel over the stroke) with its centre line, and a title. No bore is
drawn: the shaft is not part of the design (bore, key or clamp: to the shaft).
"""

from __future__ import annotations

import io
import math

import numpy as np

from synth.manufacture.cam.geometry import NULL_SWEEP, Outline
from synth.model import cam as cam_model

#: The drawing's layers: name -> (ACI colour, linetype, what it holds).
LAYERS = {
    "CAM_OUTLINE": (
        7,
        "CONTINUOUS",
        "the cam's outline to cut: the lobes' surface points; the fillets (r_r) and the dwell arcs on the base circle "
        "as bulges (exact arcs)",
    ),
    "PITCH_CURVE": (3, "DASHED", "the roller centre's path over each lobe (reference)"),
    "BASE_CIRCLE": (8, "DASHED", "the base circle R_b (reference; the lift is measured from it)"),
    "ROLLER": (1, "CONTINUOUS", "each follower's roller at q = 0"),
    "FOLLOWER": (5, "CONTINUOUS", "each follower's line of travel: the roller centre's radial travel over the stroke"),
    "CENTER": (2, "CENTER", "the shaft's centre mark and the followers' centre lines"),
    "NOTES": (7, "CONTINUOUS", "title and units"),
}


def polyline(shape: Outline, scale: float = 1.0) -> list:
    """The closed outline as LWPOLYLINE vertices (x, y, bulge), lengths times ``scale``: every lobe's surface
    points, the bulge 0 between them; the lobe's last point carries its end fillet (bulge tan(sweep / 4), an
    exact arc), the fillet's end (the roller's lowest point on the base circle) the dwell arc, the dwell arc's end
    the next lobe's start fillet, which ends on that lobe's first point. An arc of no sweep is left out."""
    vertices = []
    for lobe, arcs in shape.joins():
        xs, ys = lobe["cam_x"] * scale, lobe["cam_y"] * scale
        vertices += [(float(x), float(y), 0.0) for x, y in zip(xs[:-1], ys[:-1])]
        start = (float(xs[-1]), float(ys[-1]))
        for arc in arcs:
            if abs(arc["sweep"]) <= NULL_SWEEP:
                continue
            vertices.append((*start, math.tan(arc["sweep"] / 4)))
            start = (arc["end_x"] * scale, arc["end_y"] * scale)
    return vertices


def drawing(design: cam_model.CamDesign, shape: Outline, title: str) -> bytes:
    """cam.dxf (module docstring): DXF R2010 text, millimetres."""
    import ezdxf  # lazy: ezdxf (start-up time)
    from ezdxf import units  # lazy: ezdxf (start-up time)

    mm = 1e3
    doc = ezdxf.new("R2010", setup=True)
    doc.units = units.MM
    doc.header["$INSUNITS"] = units.MM
    doc.header["$MEASUREMENT"] = 1  # metric
    for name, (colour, linetype, description) in LAYERS.items():
        layer = doc.layers.add(name, color=colour, linetype=linetype)
        layer.description = description
    msp = doc.modelspace()
    msp.add_lwpolyline(polyline(shape, mm), format="xyb", close=True, dxfattribs={"layer": "CAM_OUTLINE"})
    for lobe in shape.lobes:
        pitch = [(float(x * mm), float(y * mm)) for x, y in zip(lobe["pitch_x"], lobe["pitch_y"])]
        msp.add_lwpolyline(pitch, format="xy", dxfattribs={"layer": "PITCH_CURVE"})
    r_b, r_r = float(design.base_radius) * mm, float(design.roller_radius) * mm
    msp.add_circle((0.0, 0.0), r_b, dxfattribs={"layer": "BASE_CIRCLE"})
    rho = np.concatenate([lobe["pitch_radius"] for lobe in shape.lobes]) * mm
    rho0 = float(cam_model.profile(design, [0.0])["pitch_radius"][0]) * mm
    n = int(design.followers)
    for k in range(n):
        c, s = math.cos(2 * math.pi * k / n), math.sin(2 * math.pi * k / n)
        msp.add_circle((rho0 * c, rho0 * s), r_r, dxfattribs={"layer": "ROLLER"})
        lo, hi = float(rho.min()), float(rho.max())
        msp.add_line((lo * c, lo * s), (hi * c, hi * s), dxfattribs={"layer": "FOLLOWER"})
        far = hi + 3 * r_r
        msp.add_line((0.0, 0.0), (far * c, far * s), dxfattribs={"layer": "CENTER"})
    mark = 0.3 * r_b
    msp.add_line((-mark, 0.0), (mark, 0.0), dxfattribs={"layer": "CENTER"})
    msp.add_line((0.0, -mark), (0.0, mark), dxfattribs={"layer": "CENTER"})
    text = msp.add_text(title, height=2.5, dxfattribs={"layer": "NOTES"})
    text.set_placement((-shape.radius_max * mm, -shape.radius_max * mm - 3 * r_r - 5.0))
    stream = io.StringIO()
    doc.write(stream)
    return stream.getvalue().encode("utf-8")
