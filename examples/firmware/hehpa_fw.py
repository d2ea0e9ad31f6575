#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""A small controller firmware for the HEHPA-HIL plant, written as a user's would be.

It knows the plant only through what HEHPA-HIL publishes: the DBC (io_bridge/hehpa.dbc, read with
canmatrix, so no id, bit position or scaling is written here) and the README's E2E rule (CRC-8/SAE-
J1850 in byte 0 over the data id and bytes 1..7, a 4-bit alive counter 0..14 in the low nibble of
byte 1). It talks SocketCAN through python-can, tracks the plant's Reference with two PI loops, and
speaks the run protocol: Control(start) on Status(waiting), a ValveCommand on every sample the
plant closes with Status(k), Tick(k) after it in lockstep, exit 0 on Status(stopped).

The loops, every sample (no model of the plant beyond signs):
  a_cmd = a_T + k_v (v_T - v_P) + k_x (x_T - x_P)               acceleration wanted
  p_BT  = PI(a_P - a_cmd)                                        more brake pressure, less acceleration
  u_s   = k_p (p_BT - p_B), clamped to the DBC's range           servo valve fills or vents the brake
  u_PC  = held at --u-pc                                         supply pressure valve

Usage: hehpa_fw.py --can vcan0 [--dbc FILE] [--timeout S]
"""
import argparse
import decimal
import logging
import os
import sys
import warnings

warnings.filterwarnings("ignore")  # canmatrix's own SyntaxWarnings on import
logging.basicConfig(level=logging.ERROR)  # and its notes on formats it cannot load (ldf)
import can  # noqa: E402  python3-can
import canmatrix.formats  # noqa: E402  python3-canmatrix

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_DBC = os.path.join(HERE, "..", "..", "io_bridge", "hehpa.dbc")


def crc8_sae_j1850(data):
    crc = 0xFF
    for byte in data:
        crc ^= byte
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1D) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
    return crc ^ 0xFF


def e2e_crc(data_id, payload):
    return crc8_sae_j1850(bytes([data_id & 0xFF, (data_id >> 8) & 0xFF]) + bytes(payload[1:]))


class Codec:
    """Encodes and checks frames of the DBC's messages, with the E2E header."""

    def __init__(self, dbc_path):
        self.db = canmatrix.formats.loadp_flat(dbc_path)
        self.by_id = {f.arbitration_id.id: f for f in self.db.frames}
        self.tx_counter = {}
        self.rx_counter = {}
        self.rejected = {"crc": 0, "counter": 0, "length": 0}

    def frame(self, name):
        return self.db.frame_by_name(name)

    def encode(self, name, values):
        frame = self.frame(name)
        raw = {}
        for signal in frame.signals:
            value = values.get(signal.name, 0)
            if signal.name in ("E2E_CRC", "E2E_Counter"):
                continue
            value = min(max(value, float(signal.min)), float(signal.max))  # the DBC's range
            raw[signal.name] = signal.phys2raw(decimal.Decimal(repr(float(value))))
        counter = self.tx_counter.get(name, 0)
        self.tx_counter[name] = (counter + 1) % 15
        raw["E2E_Counter"] = counter
        raw["E2E_CRC"] = 0
        payload = bytearray(frame.encode(raw))
        payload[0] = e2e_crc(frame.arbitration_id.id, payload)
        return can.Message(arbitration_id=frame.arbitration_id.id, data=payload, is_extended_id=False)

    def decode(self, message):
        """The frame's name and physical values, or None if unknown or rejected (counted)."""
        frame = self.by_id.get(message.arbitration_id)
        if frame is None or message.is_error_frame:
            return None
        data = bytes(message.data)
        if len(data) != frame.size:
            self.rejected["length"] += 1
            return None
        if data[0] != e2e_crc(frame.arbitration_id.id, data):
            self.rejected["crc"] += 1
            return None
        counter = data[1] & 0x0F
        last = self.rx_counter.get(frame.name)
        self.rx_counter[frame.name] = counter  # after a skip, follow the new sequence
        if counter > 14 or (last is not None and counter != (last + 1) % 15):
            self.rejected["counter"] += 1
            return None
        values = {name: float(s.phys_value) for name, s in frame.decode(data).items()}
        return frame.name, values


class Tracker:
    """The loop's state, kept between samples and reset at every start."""

    def __init__(self, period_s, u_pc):
        self.period_s = period_s
        self.u_pc = u_pc
        self.k_v, self.k_x = 40.0, 400.0  # 1/s, 1/s^2
        self.k_p, self.k_i = 0.05, 2.0  # V per m/s^2, V per m/s^2 per s
        self.integral = 0.0

    def step(self, reference, y):
        a_cmd = reference["a_T"] + self.k_v * (reference["v_T"] - y["v_P"]) + self.k_x * (reference["x_T"] - y["x_P"])
        error = y["a_P"] - a_cmd  # too fast: fill the brake (u_s > 0)
        u_s = self.k_p * error + self.integral
        if -10.0 < u_s < 10.0:  # anti-windup: integrate only while the valve is not saturated
            self.integral += self.k_i * error * self.period_s
        return {"u_s": u_s, "u_PC": self.u_pc}


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--can", required=True, help="SocketCAN interface (vcan0)")
    parser.add_argument("--dbc", default=DEFAULT_DBC, help="the plant's DBC (default: the repository's)")
    parser.add_argument("--period-us", type=float, default=100.0, help="the plant's I/O step [us] (the PI's dt)")
    parser.add_argument("--u-pc", type=float, default=5.0, help="pressure-control valve voltage held [V]")
    parser.add_argument("--timeout", type=float, default=30.0, help="give up after this long without a frame [s]")
    args = parser.parse_args()

    codec = Codec(args.dbc)
    plant_ids = [f.arbitration_id.id for f in codec.db.frames if "HEHPA_Plant" in f.transmitters]
    try:
        bus = can.Bus(channel=args.can, interface="socketcan",
                      can_filters=[{"can_id": i, "can_mask": 0x7FF} for i in plant_ids])
    except (OSError, can.CanError) as e:
        print("hehpa_fw: cannot open %s: %s" % (args.can, e), file=sys.stderr)
        return 2
    tracker = Tracker(args.period_us * 1e-6, args.u_pc)
    sample = {}
    reference = None
    answered = missing_reference = 0
    try:
        while True:
            message = bus.recv(timeout=args.timeout)
            if message is None:
                print("hehpa_fw: no frame from the plant for %g s" % args.timeout, file=sys.stderr)
                return 1
            decoded = codec.decode(message)
            if decoded is None:
                continue
            name, values = decoded
            if name != "Status":
                sample.update(values)  # Reference* and Sensors* of the coming sample
                continue
            state = int(values["state"])
            if state == 0:  # waiting
                tracker = Tracker(args.period_us * 1e-6, args.u_pc)
                bus.send(codec.encode("Control", {"command": 1}))
            elif state == 3:  # stopped
                break
            else:  # running or safe
                if values["reference_sent"] and all(k in sample for k in ("a_T", "v_T", "x_T")):
                    reference = {k: sample[k] for k in ("a_T", "v_T", "x_T")}
                else:
                    missing_reference += 1
                if reference is not None and all(k in sample for k in ("a_P", "v_P", "x_P", "p_B")):
                    command = tracker.step(reference, sample)
                else:
                    command = {"u_s": 0.0, "u_PC": 0.0}
                bus.send(codec.encode("ValveCommand", command))
                if int(values["mode"]) == 2:  # lockstep
                    bus.send(codec.encode("Tick", {"step": values["step"]}))
                answered += 1
            sample = {}
    finally:
        bus.shutdown()
    print("hehpa_fw: %d samples answered, %d without their reference; rejected: %s" %
          (answered, missing_reference, " ".join("%s=%d" % kv for kv in sorted(codec.rejected.items()))))
    return 0


if __name__ == "__main__":
    sys.exit(main())
