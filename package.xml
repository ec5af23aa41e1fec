<?xml version="1.0" encoding="UTF-8" standalone="no" ?>
<package format="1" xmlns="https://wiki.freecad.org/Package_Metadata">
  <name>GeomSpline</name>
  <description>Geometric splines for CAD/CAM: G1 biarc and arc splines through points, point-set fairing, fewest-arcs approximation, helix splines, double helices and scattered-data B-spline surfaces, as parametric features.</description>
  <version>0.1.0</version>
  <date>2026-12-13</date>
  <maintainer email="maintainers@users.noreply.geomspline.example">geomspline maintainers</maintainer>
  <license file="LICENSE">MIT</license>
  <icon>icons/GeomSpline.svg</icon>
  <content>
    <workbench>
      <name>GeomSpline</name>
      <classname>GeomSplineWorkbench</classname>
      <subdirectory>./freecad_workbench</subdirectory>
      <icon>icons/GeomSpline.svg</icon>
      <freecadmin>0.20.0</freecadmin>
      <tag>spline</tag>
      <tag>biarc</tag>
      <tag>CAM</tag>
      <tag>surface</tag>
      <depend type="python">numpy</depend>
      <depend type="python">scipy</depend>
    </workbench>
  </content>
</package>
