"""The workbench's GUI, as FreeCAD's Draft keeps ``draftviewproviders`` and
``draftguitools``: ``viewprovider`` (icons, curvature combs), ``panel`` (task panels),
``commands``.  Loaded only with FreeCADGui up; it imports ``objects``, never the reverse."""
