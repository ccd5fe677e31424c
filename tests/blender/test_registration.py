"""Registration is symmetric: unregister removes every class and menu entry; register again works."""

import bpy

import addon
from addon.blender import ui


def ours():
    return {c.bl_idname for c in addon.CLASSES if hasattr(c, "bl_idname")}


def registered_types():
    return {name for name in dir(bpy.types) if name.startswith(("FOOTPLANT_", "VIEW3D_PT_footplant"))}


def menu_fns(menu):
    draw = getattr(bpy.types, menu).draw
    return list(getattr(draw, "_draw_funcs", []))


def test_unregister_then_register_again():
    assert hasattr(bpy.ops.footplant, "detect") and registered_types()
    before = {m: len(menu_fns(m)) for m, _ in ui.MENUS}
    addon.unregister()
    try:
        assert not registered_types(), registered_types()
        for menu, fn in ui.MENUS:
            assert fn not in menu_fns(menu)
            assert len(menu_fns(menu)) == before[menu] - 1 or before[menu] == 0
        try:
            bpy.ops.footplant.detect.get_rna_type()
            raise AssertionError("footplant.detect still registered")
        except KeyError:
            pass
    finally:
        addon.register()
    assert registered_types()
    for menu, fn in ui.MENUS:
        assert menu_fns(menu).count(fn) == 1
    assert bpy.ops.footplant.import_take.get_rna_type() is not None


def test_every_operator_has_a_tooltip_and_described_properties():
    for cls in addon.CLASSES:
        if not issubclass(cls, bpy.types.Operator):
            continue
        assert cls.__doc__ and len(cls.__doc__.strip()) > 20, cls.__name__
        mod, op = cls.bl_idname.split(".")
        rna = getattr(getattr(bpy.ops, mod), op).get_rna_type().properties
        for name in cls.__annotations__:
            if name != "filter_glob":
                assert rna[name].description, f"{cls.__name__}.{name} has no description"


# Types the add-on could put properties on (bpy.props on a bpy.types class); none today, and unregister must
# take back whatever a future version adds.
PROP_TYPES = ("Scene", "Object", "Armature", "PoseBone", "Bone", "Action", "WindowManager", "ViewLayer")


def rna_props():
    return {t: set(getattr(bpy.types, t).bl_rna.properties.keys()) for t in PROP_TYPES}


def our_functions():
    import inspect
    import sys

    fns = []
    for name, mod in list(sys.modules.items()):
        if name == "addon" or name.startswith("addon."):
            fns += [f for _, f in inspect.getmembers(mod, inspect.isfunction) if f.__module__ == name]
    return fns


def leftovers() -> list[str]:
    """Everything of the add-on's still registered with Blender."""
    out = []
    out += [f"class {c.__name__}" for c in addon.CLASSES if c.is_registered]
    out += [f"bpy.types.{n}" for n in registered_types()]
    out += [f"bpy.ops.footplant.{n}" for n in dir(bpy.ops.footplant)]
    out += [f"menu {m}" for m, fn in ui.MENUS if fn in menu_fns(m)]
    out += [f"{t}.{p}" for t, ps in rna_props().items() for p in ps if p.startswith("footplant")]
    ours = our_functions()
    for name in dir(bpy.app.handlers):
        handlers = getattr(bpy.app.handlers, name)
        if isinstance(handlers, list):
            out += [f"handler {name}: {f.__name__}" for f in handlers if f in ours]
    out += [f"timer {f.__name__}" for f in ours if bpy.app.timers.is_registered(f)]
    kc = bpy.context.window_manager.keyconfigs.addon
    if kc is not None:
        for km in kc.keymaps:
            items = [i.idname for i in km.keymap_items]
            out += [f"keymap {km.name}: {i}" for i in items if i.startswith("footplant.")]
    prefs = [c for c in addon.CLASSES if issubclass(c, bpy.types.AddonPreferences)]
    out += [f"preferences {c.__name__}" for c in prefs if c.is_registered]
    return out


def test_unregister_removes_everything_and_register_works_again():
    assert "bpy.ops.footplant.detect" in leftovers()  # registered by the session fixture
    addon.unregister()
    try:
        assert leftovers() == [], leftovers()
        unregistered = rna_props()
        addon.register()
        assert "bpy.ops.footplant.detect" in leftovers()
        addon.unregister()
        assert leftovers() == [], leftovers()
        assert rna_props() == unregistered, "register + unregister left RNA properties behind"
    finally:
        addon.register()
    # Registered again, the add-on works.
    from helpers import SAMPLE

    assert bpy.ops.footplant.import_take(filepath=str(SAMPLE), denoise=False) == {"FINISHED"}
    assert bpy.ops.footplant.detect() == {"FINISHED"}
