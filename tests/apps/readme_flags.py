#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""The README is true to every flag: each flag a program's --help lists is documented in that
program's README section, and each flag the README names is one a program (or a script, or a tool
the README quotes) takes.

Usage: readme_flags.py HEHPA_EMU HEHPA_CTRL README.md
`run` documents the options it shares with `sim` in sim's table: its section must name the flags of
sim it does not take. Exit 0 when every check holds; otherwise each mismatch is printed, exit 1.
"""
import re
import subprocess
import sys

FLAG = re.compile(r"(?<![\w-])--[a-z][a-z0-9-]*")

# Flags the README quotes from other tools, each with where it comes from.
FOREIGN = {
    "--array": "sbatch (scripts/slurm-campaign.sh)",
    "--cpus-per-task": "sbatch",
    "--dependency": "sbatch",
    "--wrap": "sbatch",
    "--preset": "cmake",
    "--build": "cmake",
    "--install": "cmake",
    "--prefix": "cmake",
    "--qos-reliability": "ros2 topic echo",
}
# Flags of the project's scripts the README documents.
SCRIPTS = {"--main": "scripts/setup.sh"}


def help_flags(command):
    text = subprocess.run(command + ["--help"], capture_output=True, text=True, check=True).stdout
    flags = set()
    for line in text.splitlines():
        m = re.match(r"^\s+(?:-\w,)?(--[a-z][a-z0-9-]*)", line)
        if m:
            flags.add(m.group(1))
    return flags - {"--help"}


def sections(readme):
    """Heading text -> the section's text (to the next heading of its level or above), outside code fences."""
    lines = readme.splitlines()
    headings, fence = [], False
    for i, line in enumerate(lines):
        if line.startswith("```"):
            fence = not fence
        m = None if fence else re.match(r"^(#+) (.*)", line)
        if m:
            headings.append((i, len(m.group(1)), m.group(2)))
    out = {}
    for n, (i, level, title) in enumerate(headings):
        end = next((j for j, lvl, _ in headings[n + 1:] if lvl <= level), len(lines))
        out[title] = "\n".join(lines[i:end])
    return out


def section_of(all_sections, pattern):
    found = [text for title, text in all_sections.items() if re.search(pattern, title)]
    return found[0] if found else None


def main():
    emu, ctrl, readme_path = sys.argv[1:4]
    readme = open(readme_path).read()
    all_sections = sections(readme)
    problems = []
    programs = {s: [emu, s] for s in ("sim", "run", "params", "bench", "bus-load", "dbc", "idl", "campaign", "merge")}
    programs["hehpa-ctrl"] = [ctrl]
    programs["hehpa-emu"] = [emu]
    flags = {name: help_flags(cmd) for name, cmd in programs.items()}
    where = {name: (rf"^`hehpa-emu {name}\b" if name not in ("campaign", "merge", "hehpa-ctrl", "hehpa-emu")
                    else {"campaign": r"^Campaigns: `hehpa-emu campaign", "merge": r"^Campaigns: `hehpa-emu campaign",
                          "hehpa-ctrl": r"^`hehpa-ctrl", "hehpa-emu": r"^Command-line reference"}[name])
             for name in programs}
    texts = {}
    for name in programs:
        text = section_of(all_sections, where[name])
        if text is None:
            problems.append(f"README has no section for {name} (heading matching {where[name]!r})")
            text = ""
        texts[name] = set(FLAG.findall(text))
    for name, helped in flags.items():
        for flag in sorted(helped):
            if flag in texts[name]:
                continue
            if name == "run" and flag in flags["sim"] and flag in texts["sim"]:
                continue  # documented in sim's table, which run's section refers to
            problems.append(f"{name} --help lists {flag}, which its README section does not document")
    # run's section must say which of sim's options it does not take.
    for flag in sorted(flags["sim"] - flags["run"]):
        if flag not in texts["run"]:
            problems.append(f"run does not take sim's {flag}: its README section must say so")
    known = set().union(*flags.values()) | set(FOREIGN) | set(SCRIPTS) | {"--help"}
    for flag in sorted(set(FLAG.findall(readme)) - known):
        problems.append(f"README names {flag}, which no program takes")
    total = sum(len(f) for f in flags.values())
    print(f"{total} flags in {len(flags)} --help texts; {len(set(FLAG.findall(readme)))} distinct flags in the README")
    for p in problems:
        print("FAILED:", p)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
