"""The document objects of the workbench (``Part::FeaturePython`` proxies), as FreeCAD's
Draft keeps ``draftobjects``: ``base`` (the shared feature), ``properties`` (their
property rows and stored choices) and one module per kind of feature.  None imports
FreeCADGui, Qt, pivy or ``gui``: ``freecadcmd`` loads, recomputes and saves them."""
