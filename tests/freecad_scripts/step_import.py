"""Run by ``freecadcmd`` from tests/test_freecad.py: read the STEP files ``geomspline
spring`` wrote into the working folder (the solid and its centreline as one wire) and
write what FreeCAD finds in them as JSON to $GEOMSPLINE_FC_OUT."""

import json
import os

import Part

solid, axis = Part.read("spring.step"), Part.read("spring-axis.step")
flats = sorted(round(f.CenterOfMass.z, 7) for f in solid.Faces
               if type(f.Surface).__name__ == "Plane" and abs(f.normalAt(0, 0).z) > 1 - 1e-9)
ends = [axis.Wires[0].OrderedVertexes[i].Point for i in (0, -1)] if axis.Wires else []
with open(os.environ["GEOMSPLINE_FC_OUT"], "w") as f:
    json.dump({"solids": len(solid.Solids), "valid": solid.isValid(), "volume": solid.Volume, "flats": flats,
               "wires": len(axis.Wires), "edges": len(axis.Edges), "wire_edges": len(axis.Wires[0].Edges) if axis.Wires else 0,
               "length": axis.Length, "ends": [[p.x, p.y, p.z] for p in ends]}, f)
