"""Building KeyRig's Geometry Nodes groups from Python: nodes laid out by column, links, and math
shortcuts that take sockets or plain numbers (the FFD's and the wire's groups use it)."""

from __future__ import annotations

from collections.abc import Sequence

import bpy

from .ffd_groups import TAG

Socket = bpy.types.NodeSocket


class Tree:
    """Builds one node tree: nodes laid out left to right by column, links, and math shortcuts
    that take sockets or plain numbers."""

    def __init__(self, name: str, tag: dict) -> None:
        self.tree = bpy.data.node_groups.new(name, "GeometryNodeTree")
        self.tree[TAG] = tag
        self._column = 0
        self._row = 0
        self.inputs = self.node("NodeGroupInput")
        self.outputs = None

    def socket(self, name: str, kind: str, direction: str = "INPUT", **settings):
        item = self.tree.interface.new_socket(name, in_out=direction, socket_type=kind)
        for attribute, value in settings.items():
            setattr(item, attribute, value)
        return item

    def output_node(self) -> bpy.types.Node:
        self.outputs = self.node("NodeGroupOutput")
        return self.outputs

    def node(self, idname: str, **properties) -> bpy.types.Node:
        node = self.tree.nodes.new(idname)
        for attribute, value in properties.items():
            setattr(node, attribute, value)
        node.location = (self._column * 220.0, -self._row * 180.0)
        self._row += 1
        return node

    def next_column(self) -> None:
        self._column += 1
        self._row = 0

    def feed(self, target: Socket, value: Socket | float | Sequence[float]) -> None:
        if isinstance(value, bpy.types.NodeSocket):
            self.tree.links.new(value, target)
        else:
            target.default_value = value

    def math(self, operation: str, *values, clamp: bool = False) -> Socket:
        node = self.node("ShaderNodeMath", operation=operation, use_clamp=clamp)
        for target, value in zip(node.inputs, values):
            self.feed(target, value)
        return node.outputs[0]

    def vector_math(self, operation: str, *values) -> Socket:
        node = self.node("ShaderNodeVectorMath", operation=operation)
        vectors = [socket for socket in node.inputs if socket.type == "VECTOR"]
        for target, value in zip(vectors, values):
            self.feed(target, value)
        return node.outputs["Vector"]

    def scale(self, vector: Socket, factor: Socket | float) -> Socket:
        node = self.node("ShaderNodeVectorMath", operation="SCALE")
        self.feed(node.inputs[0], vector)
        self.feed(node.inputs["Scale"], factor)
        return node.outputs["Vector"]

    def dot(self, a: Socket, b: Socket) -> Socket:
        node = self.node("ShaderNodeVectorMath", operation="DOT_PRODUCT")
        self.feed(node.inputs[0], a)
        self.feed(node.inputs[1], b)
        return node.outputs["Value"]

    def weighted_sum(self, weights: Sequence[Socket], values: Sequence[Socket]) -> Socket:
        """Σ W_c·V_c for vector weights (w, w, w): one multiply and then multiply-adds."""
        total = self.vector_math("MULTIPLY", weights[0], values[0])
        for weight, value in zip(weights[1:], values[1:]):
            total = self.vector_math("MULTIPLY_ADD", weight, value, total)
        return total

    def group(self, tree: bpy.types.NodeTree) -> bpy.types.Node:
        return self.node("GeometryNodeGroup", node_tree=tree)

    def transform(self, idname: str, vector: Socket, matrix: Socket) -> Socket:
        """A vector through a matrix: Transform Point, or Transform Direction (no translation)."""
        node = self.node(idname)
        self.feed(node.inputs[0], vector)
        self.feed(node.inputs["Transform"], matrix)
        return node.outputs[0]

    def switch(self, kind: str, condition: Socket, false: Socket | float,
               true: Socket | float) -> Socket:
        node = self.node("GeometryNodeSwitch", input_type=kind)
        self.feed(node.inputs["Switch"], condition)
        self.feed(node.inputs["False"], false)
        self.feed(node.inputs["True"], true)
        return node.outputs[0]
