<?xml version="1.0" encoding="UTF-8" standalone="no" ?>
<package format="1" xmlns="https://wiki.freecad.org/Package_Metadata">
  <name>GeomSpline</name>
  <description>Geometric splines for CAD/CAM: G1 biarc and arc splines through points, point-set fairing, fewest-arcs approximation, helix splines, double helices and scattered-data B-spline surfaces, as parametric features.</description>
  <!-- the same as geomspline.__version__ (tests/test_freecad.py checks it) -->
  <version>0.1.0</version>
  <date>2026-12-15</date>
  <maintainer email="maintainers@users.noreply.geomspline.example">geomspline maintainers</maintainer>
  <license file="LICENSE">MIT</license>
  <url type="repository" branch="main">https://git.geomspline.example/geomspline/geomspline</url>
  <url type="bugtracker">https://git.geomspline.example/geomspline/geomspline/issues</url>
  <url type="readme">https://git.geomspline.example/geomspline/geomspline/blob/main/README.md</url>
  <icon>freecad/geomspline/icons/GeomSpline.svg</icon>
  <freecadmin>0.20.0</freecadmin>
  <pythonmin>3.10</pythonmin>
  <content>
    <workbench>
      <name>GeomSpline</name>
      <classname>GeomSplineWorkbench</classname>
      <!-- the repository root: it holds the freecad.geomspline namespace package that
           FreeCAD imports, and the geomspline package beside it -->
      <subdirectory>./</subdirectory>
      <icon>freecad/geomspline/icons/GeomSpline.svg</icon>
      <freecadmin>0.20.0</freecadmin>
      <pythonmin>3.10</pythonmin>
      <tag>spline</tag>
      <tag>biarc</tag>
      <tag>CAM</tag>
      <tag>surface</tag>
      <depend type="python">numpy</depend>
      <depend type="python">scipy</depend>
      <depend type="python">threadpoolctl</depend>
    </workbench>
  </content>
</package>
