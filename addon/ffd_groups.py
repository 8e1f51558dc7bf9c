"""Finding KeyRig's FFD node groups again, and deciding whether one can be trusted.

Each group carries a ``keyrig_ffd`` tag (its kind, parameters and recipe) and is found by it, not
by its name, which users may change. A group is reused only while it is sound (``problem``):
every nested group it needs is still there and sound, and its interface, nodes, links and
settings still have the fingerprint taken when it was built. Otherwise a new one is built, so a
deleted nested group, a node removed inside one, or a user's group carrying a copy of the tag
never stands in for KeyRig's.
"""

from __future__ import annotations

import hashlib

import bpy

#: Bumped whenever a group's recipe changes, so files made by older recipes keep their groups
#: and new objects get new ones.
RECIPE = 3
#: The custom property each KeyRig group carries: its kind and parameters, and the recipe.
TAG = "keyrig_ffd"
#: The custom property holding the group's fingerprint as built (see fingerprint).
FINGERPRINT = "keyrig_ffd_fingerprint"


def tag_of(tree: bpy.types.NodeTree | None) -> dict | None:
    """The ``keyrig_ffd`` tag of a group as a dict, or None (no group, no tag, or not a dict)."""
    tag = tree.get(TAG) if tree is not None else None
    return tag.to_dict() if hasattr(tag, "to_dict") else None


#: The node settings a fingerprint includes (those KeyRig sets), where a node has them.
_SETTINGS = ("operation", "data_type", "domain", "input_type", "component", "transform_space",
             "use_clamp", "clamp", "mute")


def _plain(value: object) -> object:
    if isinstance(value, bpy.types.ID):
        return value.name
    return tuple(value) if hasattr(value, "__len__") and not isinstance(value, str) else value


def fingerprint(tree: bpy.types.NodeTree) -> str:
    """A digest of what the group computes: its interface, every node's type, settings and
    unlinked input values (a nested group by its tag, not its name, which users may change),
    and every link. Node order is not part of it: selecting a node in the editor reorders them."""
    parts: list[object] = [
        (item.item_type, getattr(item, "in_out", ""), item.name, getattr(item, "socket_type", ""))
        for item in tree.interface.items_tree
    ]
    for node in sorted(tree.nodes, key=lambda node: node.name):
        settings = [getattr(node, name) for name in _SETTINGS if hasattr(node, name)]
        if node.type == "GROUP":
            settings.append(tag_of(node.node_tree))
        values = [_plain(socket.default_value) for socket in node.inputs
                  if not socket.is_linked and hasattr(socket, "default_value")]
        parts.append((node.name, node.bl_idname, settings, values))
    parts.extend(sorted((link.from_node.name, link.from_socket.identifier, link.to_node.name,
                         link.to_socket.identifier) for link in tree.links))
    return hashlib.sha256(repr(parts).encode()).hexdigest()


def problem(tree: bpy.types.NodeTree, checked: dict[int, str | None] | None = None) -> str | None:
    """Why a KeyRig group cannot be trusted to compute what its tag says, in the user's words, or
    None when it is sound: each of its group nodes still has a group, that group is a sound
    KeyRig group, and the group's fingerprint is the one taken when it was built (a user's own
    group given KeyRig's tag has none). Groups of older recipes were built without a fingerprint
    and are trusted as they are. `checked` remembers groups already looked at, by
    ``session_uid``, when many are checked at once."""
    checked = {} if checked is None else checked
    if tree.session_uid not in checked:
        checked[tree.session_uid] = _problem(tree, checked)
    return checked[tree.session_uid]


def _problem(tree: bpy.types.NodeTree, checked: dict[int, str | None]) -> str | None:
    tag = tag_of(tree)
    if tag is None:
        return f"'{tree.name}' is not a KeyRig group"
    if tag.get("recipe") != RECIPE:
        return None
    for node in tree.nodes:
        if node.type != "GROUP":
            continue
        if node.node_tree is None:
            return f"its node '{node.name}' lost its nested group"
        inner = problem(node.node_tree, checked)
        if inner is not None:
            return inner
    if tree.get(FINGERPRINT) != fingerprint(tree):
        return f"'{tree.name}' is not as KeyRig built it"
    return None


def cached(tag: dict, build) -> bpy.types.NodeTree:
    """The sound local group tagged `tag` (and this recipe), or a new one from build(tag)."""
    tag = dict(tag, recipe=RECIPE)
    checked: dict[int, str | None] = {}
    for tree in bpy.data.node_groups:
        if tree.library is None and tag_of(tree) == tag and problem(tree, checked) is None:
            return tree
    tree = build(tag)
    tree[FINGERPRINT] = fingerprint(tree)
    return tree
