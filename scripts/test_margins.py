#!/usr/bin/env python3
"""How close each test of a preset came to its timeout.

    test_margins.py BUILD_DIR [--fraction 0.5] [--strict]

Reads BUILD_DIR/junit.xml (ctest --output-junit) for each test's time, the
tests' TIMEOUT properties from `ctest --show-only=json-v1` and the preset's
default timeout from CMakePresets.json (the preset is BUILD_DIR's name).
Prints the five slowest tests with their share of the timeout and a WARNING
line for each test above --fraction (issue 21: every test at least 2x below
its timeout, so that a slower machine of this kind passes too). Exit 0
unless --strict and a test is above the fraction, or the inputs are missing.
"""
import json
import os
import subprocess
import sys
import xml.etree.ElementTree as ET

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "test", "integration"))
from harness import take_flag, take_option  # noqa: E402


def main():
    args = sys.argv[1:]
    strict = take_flag(args, "--strict")
    fraction = take_option(args, "--fraction", 0.5, float)
    if len(args) != 1:
        print(__doc__.strip().splitlines()[2].strip(), file=sys.stderr)
        return 2
    build = args[0]
    preset = os.path.basename(os.path.normpath(build))
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    with open(os.path.join(here, "CMakePresets.json")) as f:
        presets = json.load(f)
    default = 1500.0  # ctest's own default
    for p in presets.get("testPresets", []):
        if p["name"] == preset:
            default = float(p.get("execution", {}).get("timeout", default))
    junit = os.path.join(build, "junit.xml")
    if not os.path.isfile(junit):
        print(f"test_margins: error: {junit} missing (ctest --output-junit junit.xml)", file=sys.stderr)
        return 1
    shown = subprocess.run(["ctest", "--test-dir", build, "--show-only=json-v1"], capture_output=True, text=True)
    if shown.returncode != 0:
        print(f"test_margins: error: ctest --show-only in {build}: {shown.stderr.strip()[-200:]}", file=sys.stderr)
        return 1
    timeouts = {}
    for t in json.loads(shown.stdout).get("tests", []):
        timeout = default
        for prop in t.get("properties", []):
            if prop.get("name") == "TIMEOUT":
                timeout = float(prop["value"])
        timeouts[t["name"]] = timeout
    rows = []
    for case in ET.parse(junit).getroot().iter("testcase"):
        name = case.get("name")
        status = case.get("status", "run")
        if status in ("notrun", "disabled") or name not in timeouts:
            continue
        rows.append((float(case.get("time", "0")) / timeouts[name], float(case.get("time", "0")), timeouts[name], name))
    rows.sort(reverse=True)
    print(f"test_margins {preset}: {len(rows)} tests; the slowest against their timeouts:")
    for share, took, timeout, name in rows[:5]:
        print(f"  {name:48s} {took:8.1f} s of {timeout:6.0f} s ({share:.0%})")
    over = [r for r in rows if r[0] > fraction]
    for share, took, timeout, name in over:
        print(f"test_margins {preset}: WARNING: {name} took {took:.1f} s, {share:.0%} of its {timeout:.0f} s timeout "
              f"(more than {fraction:.0%}): a slower machine may time out")
    return 1 if strict and over else 0


if __name__ == "__main__":
    sys.exit(main())
