"""Names of robots and sources: zero-padded, and each prefix is the name and a slash."""

from masnet_mj.naming import robot_name, robot_prefix, source_name, source_prefix


def test_names_are_zero_padded_to_two_digits():
    assert [robot_name(i) for i in (0, 7, 12)] == ["robot_00", "robot_07", "robot_12"]
    assert [source_name(j) for j in (0, 3)] == ["source_00", "source_03"]


def test_prefix_is_the_name_and_a_slash():
    assert robot_prefix(4) == "robot_04/"
    assert source_prefix(4) == "source_04/"
