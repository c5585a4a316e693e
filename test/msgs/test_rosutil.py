"""multigait_msgs_py.rosutil.ImuByStamp: /imu paired with /joint_states by stamp."""

from types import SimpleNamespace

from multigait_msgs_py.rosutil import ImuByStamp


def _msg(sec, nanosec, tag=None):
    return SimpleNamespace(header=SimpleNamespace(stamp=SimpleNamespace(sec=sec, nanosec=nanosec)), tag=tag)


def test_an_imu_pairs_with_the_state_of_its_stamp_and_old_ones_go():
    imus = ImuByStamp(keep=3)
    for k in range(5):
        imus.add(_msg(1, 20_000_000 * k, tag=k))
    assert imus.for_state(_msg(1, 40_000_000), exact=True, within=0.02).tag == 2
    assert imus.for_state(_msg(1, 0), exact=True, within=0.02) is None  # dropped: only 3 kept
    assert imus.for_state(_msg(1, 90_000_000), exact=True, within=0.02) is None  # sim time: the stamp or none


def test_wall_stamps_take_the_newest_imu_within_the_bound():
    imus = ImuByStamp()
    imus.add(_msg(5, 0, tag="a"))
    imus.add(_msg(5, 10_000_000, tag="b"))
    assert imus.for_state(_msg(5, 25_000_000), exact=False, within=0.02).tag == "b"
    assert imus.for_state(_msg(5, 40_000_000), exact=False, within=0.02) is None
