#!/usr/bin/env python3
"""Metrics (issue 15, item 3) with real processes on loopback: the server's
`metrics` command on its TCP command channel and the client's GET /metrics
on its page server, both parsed by a strict parser of the Prometheus text
format (exposition.py) and checked against what was sent and recorded.

    metrics_test.py BINDIR CRANE_TOML CALIB_DIR (parser|server|client)"""

import os
import socket
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "integration"))
sys.path.insert(0, HERE)
from harness import (Failure, Rig, check, free_port_block, free_port_pair, only_file, read_recording,  # noqa: E402
                     recv_all, run_case)
import exposition  # noqa: E402

SERIALS = [1193046 + i for i in range(6)]  # config/crane.toml [units] 1..6


def server_metrics(port, timeout_s=3.0):
    """`metrics` on TCP port: the reply up to its `# EOF` line, parsed."""
    with socket.create_connection(("127.0.0.1", port), timeout=timeout_s) as s:
        s.sendall(b"metrics\n")
        data = b""
        while not data.endswith(b"# EOF\n"):
            chunk = s.recv(65536)
            if not chunk:
                raise Failure(f"connection closed before '# EOF': {data[-200:]!r}")
            data += chunk
    text = data.decode()
    try:
        return exposition.parse(text, allow_eof=True), text
    except exposition.ExpositionError as e:
        raise Failure(f"server metrics: {e}\n{text}")


def scrape(port, timeout_s=3.0):
    """GET /metrics over a real socket: (families, text, content type)."""
    with socket.create_connection(("127.0.0.1", port), timeout=timeout_s) as s:
        s.sendall(b"GET /metrics HTTP/1.1\r\nHost: localhost\r\n\r\n")
        data = recv_all(s)
    head, _, body = data.partition(b"\r\n\r\n")
    lines = head.decode().split("\r\n")
    check(lines[0] == "HTTP/1.1 200 OK", f"GET /metrics: {lines[0]}")
    headers = {k.lower(): v.strip() for k, v in (h.split(":", 1) for h in lines[1:])}
    check(int(headers["content-length"]) == len(body), "Content-Length does not match the body")
    text = body.decode()
    try:
        return exposition.parse(text), text, headers["content-type"]
    except exposition.ExpositionError as e:
        raise Failure(f"/metrics: {e}\n{text}")


def case_parser(_rig, _crane, _calib):
    """The test's parser is strict: each broken exposition below is refused
    (so the other cases' parse() can fail), a good one is read back."""
    good = ('# HELP a_total A.\n# TYPE a_total counter\na_total{x="q\\"uote\\\\"} 3\n'
            '# HELP h Hist.\n# TYPE h histogram\nh_bucket{le="0.1"} 1\nh_bucket{le="+Inf"} 2\nh_sum 0.3\nh_count 2\n')
    fams = exposition.parse(good)
    check(fams["a_total"].value(x='q"uote\\') == 3 and fams["h"].value("h_count") == 2, "good text misread")
    bad = {
        "sample before TYPE": "a 1\n# TYPE a gauge\n",
        "no TYPE": "# HELP a A.\na 1\n",
        "not cumulative": '# TYPE h histogram\nh_bucket{le="1"} 3\nh_bucket{le="2"} 2\nh_bucket{le="+Inf"} 3\nh_sum 1\nh_count 3\n',
        "+Inf != count": '# TYPE h histogram\nh_bucket{le="1"} 1\nh_bucket{le="+Inf"} 2\nh_sum 1\nh_count 3\n',
        "no +Inf": '# TYPE h histogram\nh_bucket{le="1"} 1\nh_sum 1\nh_count 1\n',
        "bad escape": '# TYPE a gauge\na{x="\\q"} 1\n',
        "duplicate series": '# TYPE a gauge\na{x="1"} 1\na{x="1"} 2\n',
        "families interleaved": "# TYPE a gauge\n# TYPE b gauge\na 1\nb 1\na{x=\"2\"} 1\n",
        "negative counter": "# TYPE c_total counter\nc_total -1\n",
        "junk value": "# TYPE a gauge\na 1O\n",
        "other comment": "# TYPE a gauge\n# hello\na 1\n",
        "no final newline": "# TYPE a gauge\na 1",
        "TYPE twice": "# TYPE a gauge\n# TYPE a counter\na 1\n",
    }
    for what, text in bad.items():
        try:
            exposition.parse(text)
        except exposition.ExpositionError:
            continue
        raise Failure(f"the parser accepted a broken exposition ({what})")
    try:
        exposition.parse("# TYPE a gauge\na 1\n", allow_eof=True)
        raise Failure("the parser accepted a reply without '# EOF'")
    except exposition.ExpositionError:
        pass


def case_server(rig, _crane, _calib):
    """GIVEN a server reading a stream of 600 frames with faults and an
    unplug/replug, WHEN `metrics` is sent on its command channel (directly,
    and typed into a client), THEN the reply parses, ends in `# EOF`, and
    counts what happened: frames read = frames sent = datagrams = 600,
    checksum failures > 0, one device loss and one reopen, this connection;
    and the client prints the whole block and matches the next reply."""
    port = free_port_pair()
    link = rig.path("tty")
    rig.replayer("replay", link, "--generate", "600", "--rate-hz", "1000", "--faults-every", "25",
                 "--unplug-after", "300", "--unplug-for-s", "0.3", "--start-delay-s", "0.5", "--linger-s", "30")
    rig.wait_for_path(link)
    rig.server("server", port, link)
    rig.wait_for_text("server", "command channel on TCP")
    before, _ = server_metrics(port + 1)
    check(before["boomsense_server_frames_read_total"].value() == 0, "frames counted before any were sent")
    end = time.monotonic() + 10
    while time.monotonic() < end:
        fams, text = server_metrics(port + 1)
        if fams["boomsense_server_frames_read_total"].value() >= 600 and \
                fams["boomsense_server_device_reopens_total"].value() >= 1:
            break
        time.sleep(0.1)
    v = lambda name: fams[name].value()  # noqa: E731
    check(v("boomsense_server_frames_read_total") == 600, f"frames read {v('boomsense_server_frames_read_total')}\n{text}")
    check(v("boomsense_server_frames_sent_total") == 600 and v("boomsense_server_datagrams_sent_total") == 600,
          f"sent {v('boomsense_server_frames_sent_total')} frames in {v('boomsense_server_datagrams_sent_total')} datagrams")
    check(v("boomsense_server_send_errors_total") == 0 and v("boomsense_server_frames_dropped_total") == 0,
          "send errors on loopback")
    check(v("boomsense_server_checksum_failures_total") > 0 and v("boomsense_server_bytes_skipped_total") > 0,
          "the faults were not counted")
    check(v("boomsense_server_bytes_read_total") >= 600 * 24 + v("boomsense_server_bytes_skipped_total"),
          "fewer bytes read than frames and skipped bytes")
    check(v("boomsense_server_device_losses_total") == 1 and v("boomsense_server_device_reopens_total") == 1,
          "the unplug was not counted once")
    check(v("boomsense_server_device_open") == 1, "device not open")
    check(v("boomsense_server_command_connections") == 1, "this connection is not counted")
    check(v("boomsense_server_command_connections_accepted_total") >= 2, "connections accepted not counted")
    check(fams["boomsense_server_info"].value(device=link) == 1, "info metric without the device")
    # Typed into a client: the block is printed whole, then `status` is
    # still matched to its own reply (the block did not desynchronise it).
    client = rig.client("client", "--server", "127.0.0.1", str(port), "--output", rig.path("rec"),
                        "--ping-interval-s", "0.05", stdin=subprocess.PIPE)
    rig.wait_for_text("client", "receiving from 1 server(s)")
    out_path = rig.path("client.out")
    end = time.monotonic() + 5
    while "command channel" not in rig.stderr_of("client") and time.monotonic() < end:
        time.sleep(0.05)
    time.sleep(0.3)  # a few of the client's own pings
    client.stdin.write(b"metrics\nstatus\n")
    client.stdin.flush()
    end = time.monotonic() + 5
    while time.monotonic() < end and "status device=" not in open(out_path).read():
        time.sleep(0.05)
    time.sleep(0.3)
    client.stdin.write(b"quit\n")
    client.stdin.flush()
    check(client.wait(timeout=5) == 0, "client exit")
    prefix = f"server 127.0.0.1:{port + 1}: "
    lines = [ln[len(prefix):] for ln in open(out_path).read().splitlines() if ln.startswith(prefix)]
    check("# EOF" in lines and lines[-1].startswith("status device="),
          f"client output: metrics block then status expected, got {lines[:3]} ... {lines[-3:]}")
    block = lines[: lines.index("# EOF") + 1]
    exposition.parse("\n".join(block) + "\n", allow_eof=True)
    check("pong" not in lines, "one of the client's own pongs was shown (replies out of step)")


def case_client(rig, crane, calib):
    """GIVEN six generated units -> six servers -> a client with the online
    estimator and --http, WHEN /metrics is scraped while they stream and
    after, THEN it parses, values move between scrapes, frames recorded per
    server equal the rows of its serial in the recording and the frames
    each server read, the latency histogram counts the angle outputs, and
    the page-client gauge counts the scraper."""
    n = 1200
    base = free_port_block(6)
    for i, serial in enumerate(SERIALS):
        link = rig.path(f"tty{i + 1}")
        rig.replayer(f"replay{i + 1}", link, "--generate", str(n), "--rate-hz", "400", "--serial", str(serial),
                     "--start-delay-s", "1.0", "--linger-s", "30")
        rig.wait_for_path(link)
        rig.server(f"server{i + 1}", base + 2 * i, link)
    client = rig.client("client", "--count", "6", "--base-port", str(base), "--config", crane, "--calib", calib,
                        "--http", "0", "--output", rig.path("rec"), "--no-status", stdin=subprocess.PIPE)
    rig.wait_for_text("client", "live page on http://127.0.0.1:", timeout_s=20)
    http = int(rig.stderr_of("client").split("live page on http://127.0.0.1:")[1].split("/")[0])
    fams, _text, ctype = scrape(http)
    check(ctype.startswith("text/plain; version=0.0.4"), f"Content-Type {ctype}")
    check(fams["boomsense_client_page_clients"].value() >= 1, "the scraper is not among the page clients")
    check(fams["boomsense_client_mqtt_connected"].value() == 0, "MQTT connected without a publisher")
    # While streaming: two scrapes 0.5 s apart, the second counts more.
    end = time.monotonic() + 15
    first = None
    while time.monotonic() < end:
        fams, _t, _c = scrape(http)
        rec = sum(v for nm, _l, v in fams["boomsense_client_frames_recorded_total"].samples)
        if rec > 0 and first is None:
            first = rec
            time.sleep(0.5)
            continue
        if first is not None:
            check(rec > first, f"frames recorded did not move: {first} then {rec}")
            break
        time.sleep(0.05)
    check(first is not None, "no frame recorded within 15 s")
    # After the streams: every count final.
    end = time.monotonic() + 20
    while time.monotonic() < end:
        fams, text, _c = scrape(http)
        if all(fams["boomsense_client_frames_recorded_total"].value(server=f"127.0.0.1:{base + 2 * i}") >= n
               for i in range(6)):
            break
        time.sleep(0.2)
    time.sleep(0.3)  # a last publication of the estimator's part
    fams, text, _c = scrape(http)
    server_reads = [server_metrics(base + 2 * i + 1)[0]["boomsense_server_frames_read_total"].value()
                    for i in range(6)]
    client.stdin.write(b"quit\n")
    client.stdin.flush()
    check(client.wait(timeout=10) == 0, "client exit")
    rows = read_recording(only_file(rig.dir, "rec_"))
    for i, serial in enumerate(SERIALS):
        srv = f"127.0.0.1:{base + 2 * i}"
        recorded = fams["boomsense_client_frames_recorded_total"].value(server=srv, unit=str(i + 1))
        in_file = sum(1 for f, _s, _r in rows if f[7] == serial)
        check(recorded == in_file == server_reads[i] == n,
              f"unit {i + 1}: metrics {recorded}, file {in_file}, server read {server_reads[i]}, sent {n}")
        check(fams["boomsense_client_frames_lost_total"].value(server=srv) == 0, f"{srv}: losses on loopback")
        check(fams["boomsense_client_frames_duplicate_total"].value(server=srv) == 0, f"{srv}: duplicates")
        check(fams["boomsense_client_unit_frames_total"].value(unit=str(i + 1), serial=str(serial), server=srv) == n,
              f"unit {i + 1}: the estimator's frame count")
        offset = fams["boomsense_client_unit_clock_offset_seconds"].value(unit=str(i + 1))
        check(abs(offset - time.time()) < 3600, f"unit {i + 1}: clock offset {offset} is not about now")
        fams["boomsense_client_unit_clock_drift_ppm"].value(unit=str(i + 1))
        check(fams["boomsense_client_command_channel_connected"].value(server=srv) == 1, f"{srv}: command channel")
    hist = fams["boomsense_client_frame_to_angle_latency_seconds"]
    count = hist.value("boomsense_client_frame_to_angle_latency_seconds_count")
    outputs = fams["boomsense_client_angle_outputs_total"].value()
    check(count > 0 and count == outputs, f"latency histogram counts {count}, angle outputs {outputs}")
    total_s = hist.value("boomsense_client_frame_to_angle_latency_seconds_sum")
    check(0 < total_s / count < 0.1, f"mean latency {total_s / count} s")
    check(fams["boomsense_client_rows_estimated_total"].value() == 6 * n, "rows estimated")
    check(fams["boomsense_client_impacts_detected_total"].value() == 0, "impacts without an impacts calibration")
    print(f"client: {outputs} angle outputs, mean frame->angle {1e3 * total_s / count:.3f} ms; "
          f"{len(text.splitlines())} lines of /metrics")


def main():
    if len(sys.argv) != 5 or sys.argv[4] not in CASES:
        print(f"usage: {sys.argv[0]} BINDIR CRANE_TOML CALIB_DIR ({'|'.join(CASES)})", file=sys.stderr)
        return 2
    bindir, crane, calib, name = sys.argv[1], os.path.abspath(sys.argv[2]), os.path.abspath(sys.argv[3]), sys.argv[4]
    return run_case(Rig(bindir, "metrics_" + name), name, CASES[name], crane, calib,
                    errors=(Failure, exposition.ExpositionError), tail=2000)


CASES = {"parser": case_parser, "server": case_server, "client": case_client}

if __name__ == "__main__":
    sys.exit(main())
