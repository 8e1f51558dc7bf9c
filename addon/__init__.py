"""KeyRig: keyframe interpolators, motion retiming, a Bernstein lattice FFD and wires for Blender.

This file only wires modules together: each module registers and unregisters its own classes.
"""

import importlib

from . import (
    anim_data, curve_modes, ffd_geometry, ffd_groups, ffd_nodes, ffd_operators, ffd_rig, ffd_ui, interpolate,
    interpolate_ui, keymap, location_paths, node_builder, node_inputs, outcome, pipeline, pipeline_job, preset_library,
    retime, retime_ui, rotation_keys, sidebar, trail_keys, trail_operators, trail_overlay, trail_ui, trails, wire_nodes,
    wire_operators, wire_rig, wire_ui,
)
from .core import (
    arrays, basis, checks, ffd, interpolation, joins, pipeline as core_pipeline, presets, rotation, spatial, timing,
    trail, wire,
)

if "_RELOAD_ORDER" in locals():
    # Re-running this file (importlib.reload, or Blender's "Reload Scripts") must re-run the
    # sub-modules too, each after the modules it imports from.
    for _module in _RELOAD_ORDER:  # noqa: F821 (set by the previous run of this file)
        importlib.reload(_module)

_RELOAD_ORDER = (
    arrays, basis, checks, ffd, interpolation, joins, timing, presets, core_pipeline, rotation, spatial, trail, wire,
    anim_data, curve_modes, outcome, sidebar, preset_library, rotation_keys, location_paths, trails, trail_keys,
    trail_overlay, trail_operators, trail_ui, interpolate, interpolate_ui, retime, retime_ui, node_inputs, ffd_groups,
    node_builder, ffd_geometry, ffd_nodes, ffd_rig, ffd_operators, ffd_ui, wire_nodes, wire_rig, wire_operators,
    wire_ui, keymap, pipeline_job, pipeline,
)
# Registered in this order (panels after their parents), unregistered in reverse.
_MODULES = (sidebar, preset_library, rotation_keys, interpolate, interpolate_ui, retime, retime_ui, ffd_operators,
            ffd_ui, wire_operators, wire_ui, trail_overlay, trail_operators, trail_ui,
            keymap, pipeline)


def register() -> None:
    for module in _MODULES:
        module.register()


def unregister() -> None:
    for module in reversed(_MODULES):
        module.unregister()
