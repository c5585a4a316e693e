"""multigait_msgs_py.schemas.message_class: the one resolver of type names, for the recorder and the bridge."""

import pytest

from multigait_msgs_py import topics
from multigait_msgs_py.schemas import MessageTypeMissing, message_class


def test_every_stack_topic_type_resolves_to_its_rclpy_class():
    for topic, msgtype in topics.TOPIC_TYPES.items():
        cls = message_class(msgtype)
        pkg, _, name = msgtype.split("/")
        assert cls.__name__ == name and cls.__module__.startswith(pkg), topic


@pytest.mark.parametrize("bad", ["sensor_msgs/msg/NoSuchType", "no_such_pkg/msg/X", "JointState", "a/b/c/d"])
def test_missing_or_malformed_type_names_raise_one_clear_error(bad):
    with pytest.raises(MessageTypeMissing, match="not installed"):
        message_class(bad)


def test_the_bag_tools_wrap_it_in_their_own_error():
    from multigait_control.bags.ros import message_class as bag_message_class
    from multigait_control.bags.types import BagError

    with pytest.raises(BagError, match="NoSuchType"):
        bag_message_class("sensor_msgs/msg/NoSuchType")
