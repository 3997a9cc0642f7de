"""Copies of one model's bodies and actuators into a scene spec, in time linear in the scene.

World-side (MuJoCo). ``MjSpec.attach`` checks every attached element against the whole target
spec, so attaching n robots one by one costs about n^2 (30 s for 1000 robots). Copying each
element's attributes into fresh elements of the scene (``add_body``, ``add_joint``, ...) gives
the same compiled model, element for element and in the same order (tests/test_world.py
compares every array of the two), at a cost linear in n.

The copies carry their values, not their default classes: a spec read from XML already holds
the values its classes gave, and compiling does not apply classes again.
"""

from __future__ import annotations

from typing import Any

import mujoco

#: Attributes that identify an element or link it to its spec, not values to copy.
_NOT_COPIED = frozenset(
    {"name", "id", "parent", "classname", "childclass", "signature", "compiler", "info", "frame"}
)
#: Children of a body, in the order the compiler numbers them.
_CHILD_KINDS = (("joints", "add_joint"), ("geoms", "add_geom"), ("sites", "add_site"))


def _copy_values(source: Any, target: Any) -> None:
    """Set every plain attribute of ``target`` to ``source``'s."""
    for attr in dir(source):
        if attr.startswith("_") or attr in _NOT_COPIED:
            continue
        value = getattr(source, attr)
        if callable(value):
            continue
        try:
            setattr(target, attr, value)
        except (AttributeError, TypeError):  # read-only views (plugin, alt) keep the default
            pass


def copy_body(source: mujoco.MjsBody, parent: mujoco.MjsBody, prefix: str) -> mujoco.MjsBody:
    """A copy of ``source`` and its subtree under ``parent``, every name prefixed.

    Args:
        source: A body of another spec.
        parent: The body of the scene to add the copy to.
        prefix: Put before every name (``"robot_00/"``).

    Returns:
        The new body.
    """
    body = parent.add_body(name=prefix + source.name)
    _copy_values(source, body)
    for kind, add in _CHILD_KINDS:
        for child in getattr(source, kind):
            element = getattr(body, add)(name=prefix + child.name if child.name else "")
            _copy_values(child, element)
    for child_body in source.bodies:
        copy_body(child_body, body, prefix)
    return body


def copy_model(spec: mujoco.MjSpec, model: mujoco.MjSpec, prefix: str) -> None:
    """Copy ``model``'s world bodies and its joint actuators into ``spec``, names prefixed.

    Equivalent to ``spec.attach(model, prefix=prefix, frame=...)`` at the origin for models of
    bodies, joints, geoms, sites and joint actuators (the robot and the source marker).

    Args:
        spec: The scene to add to.
        model: The model to copy (left unchanged).
        prefix: Put before every name, and before each actuator's joint name.
    """
    for body in model.worldbody.bodies:
        copy_body(body, spec.worldbody, prefix)
    for actuator in model.actuators:
        copy = spec.add_actuator(name=prefix + actuator.name)
        _copy_values(actuator, copy)
        # The transmission names the copied joint.
        copy.target = prefix + actuator.target
