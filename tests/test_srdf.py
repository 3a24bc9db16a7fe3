"""SRDF read/write/edit."""

from __future__ import annotations

import pytest

from setup_assist.errors import SrdfError
from setup_assist.srdf import (
    DisabledPair,
    parse_srdf,
    remove_disabled_pairs,
    update_disabled_collisions,
    write_srdf,
)

SRDF = """<?xml version="1.0"?>
<robot name="r">
  <!-- my hand-written comment -->
  <group name="arm"><chain base_link="a" tip_link="c"/></group>
  <group_state name="home" group="arm"><joint name="j1" value="0.5"/></group_state>
  <virtual_joint name="vj" type="fixed" parent_frame="world" child_link="a"/>
  <disable_collisions link1="b" link2="a" reason="Adjacent"/>
  <disable_collisions link1="a" link2="c" reason="User"/>
  <disable_collisions link1="b" link2="c"/>
  <rotor_params/>
</robot>
"""


def test_parse():
    s = parse_srdf("x.srdf", text=SRDF)
    assert s.robot_name == "r" and s.group("arm").chains == (("a", "c"),)
    assert s.group_states[0].as_dict() == {"j1": 0.5}
    assert s.disabled_keys() == {("a", "b"), ("a", "c"), ("b", "c")}
    assert s.disabled[2].reason is None and s.disabled[0].line == 7
    assert s.unknown_elements == (("rotor_params", 10),)


def test_roundtrip_write_parse():
    s = parse_srdf("x.srdf", text=SRDF)
    s2 = parse_srdf("y.srdf", text=write_srdf(s))
    assert s2.groups == s.groups and s2.group_states == s.group_states and s2.virtual_joints == s.virtual_joints
    assert [d.key for d in s2.disabled] == sorted(s.disabled_keys())
    assert all(d.link1 < d.link2 for d in s2.disabled)


def test_update_keeps_user_and_everything_else():
    new = update_disabled_collisions(SRDF, [DisabledPair("c", "b", "Never"), DisabledPair("a", "b", "Adjacent")])
    assert "my hand-written comment" in new and "<rotor_params/>" in new
    s = parse_srdf("n", text=new)
    assert {(d.link1, d.link2, d.reason) for d in s.disabled} == {("a", "b", "Adjacent"), ("a", "c", "User"), ("b", "c", "Never")}
    assert new.splitlines()[:6] == SRDF.splitlines()[:6]
    assert update_disabled_collisions(new, s.disabled) == new  # idempotent


def test_remove_is_byte_exact_elsewhere():
    out = remove_disabled_pairs(SRDF, [("c", "a")])
    assert out == SRDF.replace('  <disable_collisions link1="a" link2="c" reason="User"/>\n', "")


def test_errors():
    with pytest.raises(SrdfError) as e:
        parse_srdf("x.srdf", text="<robot><group/></robot>")
    assert "name" in e.value.message
    with pytest.raises(SrdfError):
        parse_srdf("x.srdf", text="<robot name='r'><disable_collisions link1='a'/>")
    with pytest.raises(SrdfError):
        parse_srdf("/missing.srdf")


def test_real_srdf(erd):
    s = parse_srdf(erd("panda").srdf)
    assert s.robot_name == "panda" and len(s.disabled) >= 30
