"""Pure-Python maths for KeyRig; never imports bpy."""
