"""Small flight logs written for the tests, from the formats' documentation (not from the parsers):

- ArduPilot DataFlash: each message is 0xA3 0x95, a type byte and its fields packed little-endian;
  FMT messages (type 128: Type B, Length B, Name char[4], Format char[16], Columns char[64])
  describe the others (ArduPilot's AP_Logger/LogStructure.h; format characters Q uint64, B uint8,
  h int16, I uint32, f float, N char[16]). PARM is "QNf" (TimeUS, Name, Value), MAG
  "QBhhhhhhhhhBI" (TimeUS, I, MagX-Z, OfsX-Z, MOX-Z, Health, S), the compass's LogStructure.h.
- PX4 ULog (docs: dev/log/ulog_file_format): the header "ULog" 0x01 0x12 0x35, version, uint64
  timestamp; then messages of a uint16 size, a type char and the payload: 'B' flag bits, 'F'
  formats, 'P' parameters ("<type> <name>" keys), 'A' subscriptions, 'D' data.
"""

import struct

import numpy as np

# ---- DataFlash ------------------------------------------------------------------------

_SIZES = {"Q": 8, "B": 1, "h": 2, "I": 4, "f": 4, "N": 16}
_PACK = {"Q": "Q", "B": "B", "h": "h", "I": "I", "f": "f", "N": "16s"}


class DataFlash:
    def __init__(self):
        self.out = bytearray()
        self.formats = {}
        self.fmt(128, "FMT", "BBnNZ", "Type,Length,Name,Format,Columns", fmt_self=True)

    def fmt(self, type_id, name, format_, columns, fmt_self=False):
        sizes = {"n": 4, "Z": 64, **_SIZES}
        length = 3 + sum(sizes[c] for c in format_)
        self.formats[type_id] = (name, format_)
        payload = struct.pack("<BB4s16s64s", type_id, length, name.encode(), format_.encode(), columns.encode())
        self.out += bytes([0xA3, 0x95, 128]) + payload

    def message(self, type_id, *values):
        _, format_ = self.formats[type_id]
        packed = [v.encode() if isinstance(v, str) else v for v in values]
        self.out += bytes([0xA3, 0x95, type_id]) + struct.pack("<" + "".join(_PACK[c] for c in format_), *packed)

    def parm(self, t_us, name, value):
        self.message(64, int(t_us), name, float(value))


def dataflash_log(path, readings_mg, params, changes=(), mag_rate=10.0, instance=0, mot=None):
    """A log of MAG messages of compass ``instance``: ``readings_mg`` (N, 3) the fields ArduPilot
    logged (already corrected), ``params`` logged at the start, ``changes`` (index, name, value)
    PARM messages before reading ``index``; mot (N, 3) the motor offsets logged."""
    log = DataFlash()
    log.fmt(64, "PARM", "QNf", "TimeUS,Name,Value")
    log.fmt(65, "MAG", "QBhhhhhhhhhBI", "TimeUS,I,MagX,MagY,MagZ,OfsX,OfsY,OfsZ,MOX,MOY,MOZ,Health,S")
    for name, value in params.items():
        log.parm(0, name, value)
    current = dict(params)
    k = "" if instance == 0 else str(instance + 1)
    mot = np.zeros_like(readings_mg) if mot is None else mot
    for i, (field, mo) in enumerate(zip(readings_mg, mot)):
        t = int(1e6 + i * 1e6 / mag_rate)
        for index, name, value in changes:
            if index == i:
                log.parm(t - 1, name, value)
                current[name] = value
        ofs = [int(round(current[f"COMPASS_OFS{k}_{a}"])) for a in "XYZ"]
        log.message(65, t, instance, *[int(round(v)) for v in field], *ofs, *[int(round(v)) for v in mo], 1, t)
    with open(path, "wb") as fh:
        fh.write(bytes(log.out))


# ---- ULog -------------------------------------------------------------------------------

def _ulog_message(kind, payload):
    return struct.pack("<HB", len(payload), ord(kind)) + payload


def ulog(path, topic, readings, device_id, params, rate=50.0, multi_id=0):
    """A ULog with one subscription of ``topic`` (sensor_mag or sensor_accel): timestamp,
    device_id, x, y, z."""
    out = bytearray(b"ULog\x01\x12\x35" + bytes([1]) + struct.pack("<Q", 0))
    out += _ulog_message("B", bytes(16) + struct.pack("<3Q", 0, 0, 0))
    out += _ulog_message("F", f"{topic}:uint64_t timestamp;uint32_t device_id;float x;float y;float z;".encode())
    for name, value in params.items():
        if isinstance(value, int):
            key, data = f"int32_t {name}", struct.pack("<i", value)
        else:
            key, data = f"float {name}", struct.pack("<f", value)
        out += _ulog_message("P", bytes([len(key)]) + key.encode() + data)
    out += _ulog_message("A", struct.pack("<BH", multi_id, 0) + topic.encode())
    for i, (x, y, z) in enumerate(readings):
        t = int(1e6 + i * 1e6 / rate)
        out += _ulog_message("D", struct.pack("<HQIfff", 0, t, device_id, x, y, z))
    with open(path, "wb") as fh:
        fh.write(bytes(out))
