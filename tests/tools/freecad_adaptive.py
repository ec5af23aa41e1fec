"""Real FreeCAD CAM (Path) output for the welder: a boss on a plate cleared by the
Adaptive operation (G1 moves only, with helical G1 entry ramps) and posted by
FreeCAD's linuxcnc post-processor.  FreeCAD 0.20's 3D Surface and Waterline
operations need opencamlib (``ocl``), which Debian does not package.

    GEOMSPLINE_CAM_OUT=out.ngc GEOMSPLINE_CAM_SIZE=1 freecadcmd tests/tools/freecad_adaptive.py

SIZE scales the part (tests/data/freecad-adaptive.ngc: 0.5)."""

import os

import FreeCAD
import Part
import PathScripts.PathAdaptive as PathAdaptive
import PathScripts.PathJob as PathJob
from PathScripts.post import linuxcnc_post

size = float(os.environ.get("GEOMSPLINE_CAM_SIZE", "1"))
doc = FreeCAD.newDocument("cam")
boss = Part.makeCylinder(15 * size, 10, FreeCAD.Vector(0, 0, 0))
plate = Part.makeBox(60 * size, 60 * size, 5, FreeCAD.Vector(-30 * size, -30 * size, -5))
part = doc.addObject("Part::Feature", "Part")
part.Shape = plate.fuse(boss).removeSplitter()
doc.recompute()
job = PathJob.Create("Job", [part], None)
job.GeometryTolerance.Value = 0.001
job.Tools.Group[0].HorizFeed = 10  # mm/s
job.Tools.Group[0].VertFeed = 3
doc.recompute()
model = job.Model.Group[0]
floor = [f"Face{i + 1}" for i, f in enumerate(model.Shape.Faces)
         if abs(f.CenterOfMass.z) < 1e-6 and abs(f.normalAt(0, 0).z) > 0.99]
op = PathAdaptive.Create("Adaptive")
op.Base = [(model, floor)]
op.OperationType = "Clearing"
op.Side = "Outside"
op.StepOver = 20
op.HelixAngle = 5
op.setExpression("StepDown", None)
op.StepDown.Value = 5.0
doc.recompute()
linuxcnc_post.export([op], os.environ["GEOMSPLINE_CAM_OUT"], "--no-show-editor")
