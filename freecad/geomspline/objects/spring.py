"""The compression spring feature: ``geomspline.springs.compression_spring`` as a solid,
with the spring maker's numbers."""

from geomspline.app.options import OPTIONS

from .. import shapes
from .base import BOOK, Feature
from .properties import SEGMENTS, length_text, option_rows, param_value

class CompressionSpring(Feature):
    """Helical compression spring: closed and ground ends, variable pitch, on a G2 helix
    spline (6.3.2), with the spring maker's numbers."""

    ICON = "CompressionSpring"
    ABOUT = (f"Compression spring whose centreline is a G2 helix spline ({BOOK}, §6.3.2): exact helices where "
             "the pitch is constant, C2 pitch blends from the closed end coils, a variable pitch if given, ends "
             "ground flat; rate, stress, solid height and mass below")
    METHOD = "spring"
    PROPERTIES = tuple(row for o in OPTIONS["spring"] for row in option_rows("spring", o.key, "Spring"))
    MODE_TRIGGERS = ("Ends",)
    OUTPUTS = (SEGMENTS,
               ("App::PropertyInteger", "HelixSegments", "Result", "Helix segments of the centreline", 0),
               ("App::PropertyFloat", "Rate", "Result", "Rate G d^4 / (8 D^3 n_a), N/mm", 0.0),
               ("App::PropertyLength", "SolidHeight", "Result", "Height with every coil touching", 0.0),
               ("App::PropertyLength", "Travel", "Result", "Deflection from the free length to the solid height", 0.0),
               ("App::PropertyFloat", "SolidStress", "Result", "Corrected shear stress at solid height, MPa", 0.0),
               ("App::PropertyFloat", "WahlFactor", "Result", "Wahl factor (4C - 1)/(4C - 4) + 0.615/C", 0.0),
               ("App::PropertyFloat", "SpringIndex", "Result", "Spring index C = D/d", 0.0),
               ("App::PropertyFloat", "TotalCoils", "Result", "Active and closed coils", 0.0),
               ("App::PropertyLength", "WireLength", "Result", "Length of the wire (the centreline)", 0.0),
               ("App::PropertyFloat", "Mass", "Result", "Mass of the wire, g", 0.0),
               ("App::PropertyLength", "ClosedPitch", "Result", "Pitch of the closed coils (neighbours touch)", 0.0),
               ("App::PropertyLength", "MinPitch", "Result", "Smallest pitch of the active coils", 0.0),
               ("App::PropertyLength", "MaxPitch", "Result", "Largest pitch of the active coils", 0.0),
               ("App::PropertyLength", "Deviation", "Result", "Largest distance of the centreline from its design", 0.0),
               ("App::PropertyString", "Warning", "Result", "Coils that nearly touch, buckling (empty: none)", ""))

    def hidden(self, obj):
        return {"DeadCoils", "Transition"} if obj.Ends == "open" else set()

    def prepare(self, obj, p):
        cls = type(self)
        values = {o.key: param_value(p, cls, o.prop) for o in OPTIONS["spring"]}
        for o in OPTIONS["spring"]:
            if values[o.key] is not None and o.kind != "text":
                o.check(values[o.key])
        if values["ends"] == "open":
            values["dead_coils"] = None
        values["density"] = float(values["density"])
        return 1, (tuple(sorted(values.items())),), p.Placement

    @staticmethod
    def compute(values, progress=None):
        import warnings

        from geomspline.app.workflows import spring_from_values
        from geomspline.springs import SpringWarning
        with warnings.catch_warnings():    # the buckling warning: Spring.buckling, shown in the summary
            warnings.simplefilter("ignore", SpringWarning)
            return spring_from_values(dict(values))

    def finish(self, obj, placement, spring):
        obj.HelixSegments = len(spring.centerline)
        obj.Rate, obj.SolidHeight, obj.Travel = spring.rate, spring.solid_height, spring.max_deflection
        obj.SolidStress = float(spring.shear_stress(deflection=spring.max_deflection))
        obj.WahlFactor, obj.SpringIndex, obj.TotalCoils = spring.wahl_factor, spring.spring_index, spring.total_coils
        obj.WireLength, obj.Mass = spring.wire_length, 1e6 * spring.mass
        obj.ClosedPitch = spring.closed_pitch
        obj.MinPitch, obj.MaxPitch = spring.active_pitch
        obj.Deviation = spring.deviation
        obj.Warning = "; ".join(w for w in (spring.touching, spring.buckling) if w)
        solid = shapes.spring_solid(spring)
        solid.Placement = placement
        return solid

    def summary(self, obj):
        pitch = (length_text(obj.MinPitch) if obj.MaxPitch.Value - obj.MinPitch.Value <= 1e-9 * obj.MaxPitch.Value
                 else f"{length_text(obj.MinPitch)} to {length_text(obj.MaxPitch)}")
        text = (f"rate {obj.Rate:.4g} N/mm; solid height {length_text(obj.SolidHeight)} after "
                f"{length_text(obj.Travel)} of travel, stress there {obj.SolidStress:.4g} MPa (Wahl factor "
                f"{obj.WahlFactor:.3f}); index {obj.SpringIndex:.3g}, {obj.TotalCoils:g} coils, wire "
                f"{length_text(obj.WireLength)}, {obj.Mass:.3g} g; "
                f"active pitch {pitch} (closed coils {length_text(obj.ClosedPitch)}); {obj.HelixSegments} helix "
                f"segments within {length_text(obj.Deviation)} of the design")
        return text + (f"; warning: {obj.Warning}" if obj.Warning else "")
