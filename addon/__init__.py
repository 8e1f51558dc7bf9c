"""KeyRig: keyframe interpolators, motion retiming and a Bernstein lattice FFD for Blender.

This file only wires modules together: each module registers and unregisters its own classes.
"""

if "sidebar" in locals():
    # Re-running this file (importlib.reload, or Blender's "Reload Scripts") must pick up edits
    # to the sub-modules too, not only to this file.
    import importlib

    sidebar = importlib.reload(sidebar)  # noqa: F821 (defined by the first import)
else:
    from . import sidebar

_MODULES = (sidebar,)


def register() -> None:
    for module in _MODULES:
        module.register()


def unregister() -> None:
    for module in reversed(_MODULES):
        module.unregister()
