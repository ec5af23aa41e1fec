"""Where documents saved before ``gui`` was split off find their view providers: FreeCAD
stores the view provider's module and class name in GuiDocument.xml.  GUI only."""

from .gui.viewprovider import ViewProvider  # noqa: F401
