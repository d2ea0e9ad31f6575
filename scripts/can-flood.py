#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""Floods a CAN interface with random classic frames (random 11-bit ids, lengths and payloads) through
python-can, at most at the rate a 1 Mbit/s bus carries, and says in JSON what each receiver of the
bus contract must reject: the ids, lengths and senders come from the DBC, read with canmatrix.

A frame on one of the contract's ids with that message's length gets the invalid alive counter 15, so
it is rejected whatever its CRC says: a random frame passes the 8-bit CRC and 4-bit counter by chance
1 time in 4096, which is the protection's stated limit, not what a soak tests.

Usage: can-flood.py IFACE FRAMES SEED DBC [--wait-for-id ID] [--ready-file PATH] [--bitrate BIT/S]
"""
import argparse
import json
import random
import sys
import time

import can
import canmatrix.formats


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("interface")
    parser.add_argument("frames", type=int)
    parser.add_argument("seed", type=int)
    parser.add_argument("dbc")
    parser.add_argument("--wait-for-id", type=lambda s: int(s, 0), default=None,
                        help="start once a frame with this id is seen (the controller's first command: "
                             "both ends are up)")
    parser.add_argument("--bitrate", type=float, default=1e6)
    parser.add_argument("--ready-file", default=None, help="created once the DBC is read and the socket open")
    args = parser.parse_args()

    matrix = canmatrix.formats.loadp_flat(args.dbc)
    contract = {}  # id -> (length, sender)
    for frame in matrix.frames:
        contract[frame.arbitration_id.id] = (frame.size, frame.transmitters[0] if frame.transmitters else "")

    bus = can.interface.Bus(channel=args.interface, interface="socketcan", receive_own_messages=False)
    if args.ready_file:
        open(args.ready_file, "w").close()
    if args.wait_for_id is not None:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            message = bus.recv(timeout=1.0)
            if message is not None and message.arbitration_id == args.wait_for_id:
                break
        else:
            print(f"can-flood: no frame with id {args.wait_for_id:#x} within 60 s", file=sys.stderr)
            return 1

    rng = random.Random(args.seed)
    counts = {"sent": 0, "unknown_id": 0, "by_sender": {}, "wrong_length": 0, "counter_15": 0,
              "retries": 0}
    started = time.monotonic()
    next_at = started
    for _ in range(args.frames):
        arbitration_id = rng.randrange(0x800)
        length = rng.randrange(9)
        data = bytearray(rng.randrange(256) for _ in range(length))
        known = contract.get(arbitration_id)
        if known is None:
            counts["unknown_id"] += 1
        else:
            counts["by_sender"][known[1]] = counts["by_sender"].get(known[1], 0) + 1
            if length != known[0]:
                counts["wrong_length"] += 1
            else:
                data[1] = (data[1] & 0xF0) | 0x0F
                counts["counter_15"] += 1
        message = can.Message(arbitration_id=arbitration_id, is_extended_id=False, data=data)
        # A classic frame is about 47 + 8 * length bits before stuffing: no faster than the bus.
        next_at += (47 + 8 * length) / args.bitrate
        while True:
            try:
                bus.send(message)
                break
            except can.CanOperationError:  # ENOBUFS: the interface's queue is full; wait for room
                counts["retries"] += 1
                time.sleep(1e-4)
        counts["sent"] += 1
        delay = next_at - time.monotonic()
        if delay > 2e-3:  # sleep in slices a coarse timer keeps (User Mode Linux's is milliseconds)
            time.sleep(delay)
    counts["seconds"] = round(time.monotonic() - started, 3)
    counts["frames_per_second"] = round(counts["sent"] / max(counts["seconds"], 1e-9))
    bus.shutdown()
    json.dump(counts, sys.stdout)
    print()
    return 0


if __name__ == "__main__":
    sys.exit(main())
