"""Filling a component's settings from ROS parameters, in one place for every node."""

from __future__ import annotations


def declare_params(node, defaults: dict) -> dict:
    """Declare each ROS parameter with its default and return the values, typed like the defaults.

    Parameters are declared with dynamic typing so that ``-p rate:=1000`` (an int) is
    accepted where the default is a float; a value that cannot be converted raises
    ValueError naming the parameter.
    """
    from rcl_interfaces.msg import ParameterDescriptor

    out = {}
    for name, default in defaults.items():
        value = node.declare_parameter(name, default, ParameterDescriptor(dynamic_typing=True)).value
        try:
            if isinstance(default, bool):
                out[name] = value if isinstance(value, bool) else str(value).lower() in ("1", "true", "yes")
            else:
                out[name] = type(default)(value)
        except (TypeError, ValueError):
            raise ValueError(f"parameter {name!r}: cannot use {value!r} as {type(default).__name__}") from None
    return out
