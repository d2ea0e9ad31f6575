#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""The shipped ROS 2 messages as ROS 2's own tools read them, against the types DDS carries.

Usage: ros2_messages.py SOURCE_DIR

Debian's python3-rosidl: rosidl_adapter converts each io_bridge/ros2/hehpa/msg/*.msg to IDL as a
ROS 2 build does, and rosidl_parser parses that IDL and each struct of io_bridge/hehpa.idl (the IDL
idlc compiles into the DDS transport, whose types `--ros2-names` registers as
hehpa::msg::dds_::<Name>_). For each message the test checks that both parse and that hehpa/msg/<Name>
and hehpa::msg::dds_::<Name>_ have the same members, in the same order, with the same types: what
rmw_cyclonedds needs to decode the plant's samples and to match its type to a ROS 2 node's.
Exit 0 when every check holds; otherwise each mismatch is printed and the exit is 1.
"""
import pathlib
import re
import sys
import tempfile

from rosidl_adapter.msg import convert_msg_to_idl
from rosidl_parser.definition import IdlLocator, Message
from rosidl_parser.parser import parse_idl_file


def members(idl_dir, idl_file):
    content = parse_idl_file(IdlLocator(pathlib.Path(idl_dir), pathlib.Path(idl_file))).content
    messages = content.get_elements_of_type(Message)
    assert len(messages) == 1, f"{idl_file}: {len(messages)} messages"
    structure = messages[0].structure
    name = "::".join(structure.namespaced_type.namespaces + [structure.namespaced_type.name])
    return name, [(m.name, getattr(m.type, "typename", repr(m.type))) for m in structure.members]


def main():
    source = pathlib.Path(sys.argv[1]).resolve()
    package = source / "io_bridge/ros2/hehpa"
    problems = []
    with tempfile.TemporaryDirectory(prefix="hehpa-rosidl-") as work:
        work = pathlib.Path(work)
        ros = {}
        for msg in sorted((package / "msg").glob("*.msg")):
            out = work / "from_msg"
            out.mkdir(exist_ok=True)
            idl = convert_msg_to_idl(package, "hehpa", pathlib.Path("msg") / msg.name, out)
            ros[msg.stem] = members(out, idl.relative_to(out))

        # io_bridge/hehpa.idl, one struct per file (rosidl_parser takes one message per file), each
        # struct's text as it is, in its modules.
        text = (source / "io_bridge/hehpa.idl").read_text()
        structs = re.findall(r"(@final struct (\w+)_ \{.*?\};)", text, re.S)
        dds = {}
        ours = work / "from_idl"
        ours.mkdir()
        for body, name in structs:
            (ours / f"{name}.idl").write_text("module hehpa { module msg { module dds_ {\n" + body + "\n}; }; };\n")
            dds[name] = members(ours, f"{name}.idl")

    if not ros:
        problems.append("no .msg files")
    if set(ros) != set(dds):
        problems.append(f"messages {sorted(set(ros) ^ set(dds))} are in one of .msg and hehpa.idl only")
    for name in sorted(set(ros) & set(dds)):
        ros_name, ros_members = ros[name]
        dds_name, dds_members = dds[name]
        if ros_name != f"hehpa::msg::{name}" or dds_name != f"hehpa::msg::dds_::{name}_":
            problems.append(f"{name}: types named {ros_name} and {dds_name}")
        if ros_members != dds_members:
            problems.append(f"{name}: hehpa/msg/{name} has {ros_members}, the DDS type has {dds_members}")
        for member, _ in ros_members:
            if not re.fullmatch(r"[a-z][a-z0-9_]*", member) or "__" in member or member.endswith("_"):
                problems.append(f"{name}.{member} is not a ROS 2 field name")
    fields = sum(len(m) for _, m in ros.values())
    print(f"{len(ros)} messages, {fields} fields: rosidl parses both, and they agree" if not problems else "")
    for p in problems:
        print("FAILED:", p)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
