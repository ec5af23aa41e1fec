"""STEP and BREP export of any shape (build123d, CadQuery or a raw OCP TopoDS_Shape)."""

from ..cad.occ import topods

_STEP_UNITS = {"mm": "MM", "inch": "IN"}


def write_step(shape, path, *, units="mm"):
    """Write ``shape`` to a STEP (AP214) file; returns the path."""
    from OCP.IFSelect import IFSelect_ReturnStatus
    from OCP.Interface import Interface_Static
    from OCP.Message import Message, Message_Gravity
    from OCP.STEPControl import STEPControl_StepModelType, STEPControl_Writer

    if units not in _STEP_UNITS:
        raise ValueError(f"units must be one of {sorted(_STEP_UNITS)}, got {units!r}")
    for printer in Message.DefaultMessenger_s().Printers():  # no transfer statistics on stdout,
        printer.SetTraceLevel(Message_Gravity.Message_Fail)  # as build123d and CadQuery do
    writer = STEPControl_Writer()
    Interface_Static.SetCVal_s("write.step.unit", _STEP_UNITS[units])
    if writer.Transfer(topods(shape), STEPControl_StepModelType.STEPControl_AsIs) != IFSelect_ReturnStatus.IFSelect_RetDone:
        raise ValueError("OCCT could not translate the shape to STEP")
    if writer.Write(str(path)) != IFSelect_ReturnStatus.IFSelect_RetDone:
        raise ValueError(f"could not write STEP file {path}")
    return path


def write_brep(shape, path):
    """Write ``shape`` to an OCCT BREP file; returns the path."""
    from OCP.BRepTools import BRepTools

    if not BRepTools.Write_s(topods(shape), str(path)):
        raise ValueError(f"could not write BREP file {path}")
    return path
