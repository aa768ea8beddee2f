#!/usr/bin/env python3
"""The rooms of docs/architecture.md, checked on the sources' #include lines.

Each rule names a room (files by glob) and the includes it must not have:
the live model does no I/O and knows no channel; the channels (egress) know
the output contract, not the model, the pipeline or the client library; the
client library knows no channel; firmware/ does not reach into the simulator;
no estimator library opens a file or writes to the terminal (the
calibration files are calibration_files/: their includes, and the code's
stderr, stdout, fopen and printf). Prints one line per breach (FILE:LINE:
what) and exits 1, or prints the count checked.

usage: include_rules.py SOURCE_ROOT
"""
import re
import sys
from pathlib import Path

EGRESS = [
    "client/src/live/page_payload.cpp", "client/src/live/terminal_text.cpp", "client/src/live/status_json.*",
    "client/src/live/channel_metrics.cpp", "client/src/live/http_server.cpp", "client/src/live/terminal_view.cpp",
    "client/src/live/telemetry.cpp", "client/src/live/mqtt_publisher.cpp", "client/src/live/sparkplug_*.cpp",
    "client/src/live/pose_can_output.cpp", "client/src/live/segment_sensors.cpp",
    "client/include/boomsense/live/page_payload.hpp", "client/include/boomsense/live/terminal_text.hpp",
    "client/include/boomsense/live/channel_metrics.hpp", "client/include/boomsense/live/http_server.hpp",
    "client/include/boomsense/live/terminal_view.hpp", "client/include/boomsense/live/telemetry.hpp",
    "client/include/boomsense/live/mqtt_publisher.hpp", "client/include/boomsense/live/sparkplug_*.hpp",
    "client/include/boomsense/live/pose_can_output.hpp", "client/include/boomsense/live/segment_sensors.hpp",
    "client/include/boomsense/live/estimate.hpp",
]
MODEL = [
    "client/src/live/live_estimator.cpp", "client/src/live/latency_histogram.cpp",
    "client/include/boomsense/live/live_estimator.hpp", "client/include/boomsense/live/latency_histogram.hpp",
]
IO = r'<(fstream|iostream|cstdio|sys/socket\.h|netinet/in\.h|mosquitto\.h)>|"boomsense/daemon/(log|net)\.hpp"'
# The estimator formats numbers (snprintf, so <cstdio>) but opens nothing.
FILE_IO = (r'<(fstream|iostream|filesystem|fcntl\.h|unistd\.h|sys/socket\.h|netinet/in\.h|mosquitto\.h)>'
           r'|"boomsense/(daemon|calibration_files|offline)/|"boomsense/protocol/files\.hpp"')
TERMINAL = (r'\b(stderr|stdout|std::cout|std::cerr|std::clog|fopen|fdopen|freopen|popen|tmpfile|fwrite|fputs|puts|printf'
            r'|std::print|std::ofstream|std::ifstream)\b')


def code_lines(text):
    """The lines with comments and string literals blanked (line numbers kept)."""
    text = re.sub(r'/\*.*?\*/', lambda m: re.sub(r'[^\n]', ' ', m.group(0)), text, flags=re.S)
    lines = []
    for line in text.splitlines():
        line = re.sub(r'"(\\.|[^"\\])*"', '""', line)
        lines.append(line.split("//", 1)[0])
    return lines


RULES = [
    ("the live model", MODEL,
     IO + r'|"boomsense/live/(?!estimate|latency_histogram|live_estimator)[a-z_]+\.hpp"|"boomsense/client/'),
    ("a channel (egress)", EGRESS,
     r'"boomsense/live/(live_estimator|live_side|can_follower)\.hpp"|"boomsense/(pipeline|client)/'),
    ("the client library", ["client/src/*.cpp", "client/include/boomsense/client/*.hpp"], r'"boomsense/live/'),
    ("firmware", ["firmware/**/*.cpp", "firmware/**/*.hpp"], r'"boomsense/sim/'),
    ("estimator/timing", ["estimator/timing/**/*.cpp", "estimator/timing/**/*.hpp"], IO),
    ("estimator/attitude", ["estimator/attitude/**/*.cpp", "estimator/attitude/**/*.hpp"], IO),
    ("the estimator", ["estimator/**/*.cpp", "estimator/**/*.hpp"], FILE_IO, TERMINAL),
]


def main() -> int:
    root = Path(sys.argv[1])
    include = re.compile(r'^\s*#\s*include\s*([<"][^>"]+[>"])')
    breaches, checked = [], 0
    for room, globs, forbidden, *code in RULES:
        files = set()
        for g in globs:
            matched = [p for p in root.glob(g) if p.is_file()]
            if not matched:
                breaches.append(f"{room}: no file matches {g}: a file moved or was renamed, the rule checks nothing there")
            files.update(matched)
        files = sorted(files)
        pattern = re.compile(forbidden)
        code_pattern = re.compile(code[0]) if code else None
        for path in files:
            checked += 1
            text = path.read_text(errors="replace")
            for n, line in enumerate(text.splitlines(), 1):
                m = include.match(line)
                if m and pattern.search(m.group(1)):
                    breaches.append(f"{path.relative_to(root)}:{n}: {room} must not include {m.group(1)}")
            if code_pattern:
                for n, line in enumerate(code_lines(text), 1):
                    if not include.match(line) and (c := code_pattern.search(line)):
                        breaches.append(f"{path.relative_to(root)}:{n}: {room} must not use {c.group(1)}")
    for b in breaches:
        print(b)
    if breaches:
        return 1
    print(f"include rules: {checked} files of {len(RULES)} rooms, no breach")
    return 0


if __name__ == "__main__":
    sys.exit(main())
